#!/usr/bin/env bash
# The data of the Table III seed protocol (models/README.md, "Two training seeds"): the training mix of iteration
# 98000 (six sets) and the validation set, seeds 2 and 3 of the six scenarios on hdl64 (7200 frames, 12 scenes,
# float32, 15 GB; seed 2 alone is data/sumo64_s2, manifest dea56d0c6940, seed 3 alone d24a61736a32).
# The mix's points are stored as POINTS (default f16, about 23 GB): the seed-1 runs of the thirty-seventh and
# thirty-eighth sessions read the float16 mix (manifests 6bd7599dcae0, 2a37729596eb, 18de131ff6c2, 050dc04937d8,
# ad8b46a671b0, bc263e5f266f), and so did phase 2 of the shipped 20000-iteration weights. POINTS=f32 makes the
# float32 mix that phase 1 of the shipped seed-0 weights read (37 GB; manifests be7d05c58008, 5c69abc3e1c8,
# d05c260bd309, 8ae34d9c24a7, 49aaa5f9041a, 23357fcc8a74). The same seed on the two mixes gives other weights
# (float16 rounds the points by up to 16 mm), so one array uses one mix.
# `generate` skips finished sequences, so an interrupted run of this script resumes. Usage: data.sh DATA_DIR
set -euo pipefail
D=${1:?usage: data.sh DATA_DIR}
H=${HARNESS:-./target/debug/harness}
J=${JOBS:-2}
P=${POINTS:-f16}
case "$P" in f16|f32) ;; *) echo "data.sh: POINTS must be f16 or f32, not $P" >&2; exit 2;; esac
six=4way_stop,unprotected_left,car_following,highway_merge,roundabout,dense_grid
"$H" generate --scenario unprotected_left --seeds 15-18 --frames 600 --points "$P" --jobs "$J" --out "$D/sumo64_ul"
"$H" generate --scenario roundabout --seeds 17-20 --frames 600 --points "$P" --jobs "$J" --out "$D/sumo64_rb"
"$H" generate --scenario 4way_stop,car_following --seeds 11,12 --frames 600 --points "$P" --jobs "$J" --out "$D/sumo64_4wcf"
"$H" generate --scenario roundabout,highway_merge --seeds 13-16 --frames 600 --points "$P" --jobs "$J" --out "$D/sumo64_extra"
"$H" generate --scenario unprotected_left,dense_grid --seeds 13,14 --frames 600 --points "$P" --jobs "$J" --out "$D/sumo64_extra2"
"$H" generate --scenario "$six" --seeds 11,12 --frames 600 --lidar hdl32 --points "$P" --jobs "$J" --out "$D/sumo32_train"
"$H" generate --scenario "$six" --seeds 2,3 --frames 600 --jobs "$J" --out "$D/sumo64_val23"
for d in sumo64_ul sumo64_rb sumo64_4wcf sumo64_extra sumo64_extra2 sumo32_train sumo64_val23; do
  echo "$d manifest $(sha256sum "$D/$d/manifest.json" | cut -c1-12)"
done
touch "$D/.seeds-data-complete"
