#!/usr/bin/env bash
# The data of the Table III seed protocol (models/README.md, "Two training seeds"): the training mix of iteration
# 98000 (six sets, 37 GB, manifests be7d05c58008, 5c69abc3e1c8, d05c260bd309, 8ae34d9c24a7, 49aaa5f9041a,
# 23357fcc8a74) and the validation set, seeds 2 and 3 of the six scenarios on hdl64 (7200 frames, 12 scenes, 15 GB;
# seed 2 alone is data/sumo64_s2, manifest dea56d0c6940, seed 3 alone d24a61736a32).
# `generate` skips finished sequences, so an interrupted run of this script resumes. Usage: data.sh DATA_DIR
set -euo pipefail
D=${1:?usage: data.sh DATA_DIR}
H=${HARNESS:-./target/debug/harness}
J=${JOBS:-2}
six=4way_stop,unprotected_left,car_following,highway_merge,roundabout,dense_grid
"$H" generate --scenario unprotected_left --seeds 15-18 --frames 600 --jobs "$J" --out "$D/sumo64_ul"
"$H" generate --scenario roundabout --seeds 17-20 --frames 600 --jobs "$J" --out "$D/sumo64_rb"
"$H" generate --scenario 4way_stop,car_following --seeds 11,12 --frames 600 --jobs "$J" --out "$D/sumo64_4wcf"
"$H" generate --scenario roundabout,highway_merge --seeds 13-16 --frames 600 --jobs "$J" --out "$D/sumo64_extra"
"$H" generate --scenario unprotected_left,dense_grid --seeds 13,14 --frames 600 --jobs "$J" --out "$D/sumo64_extra2"
"$H" generate --scenario "$six" --seeds 11,12 --frames 600 --lidar hdl32 --jobs "$J" --out "$D/sumo32_train"
"$H" generate --scenario "$six" --seeds 2,3 --frames 600 --jobs "$J" --out "$D/sumo64_val23"
for d in sumo64_ul sumo64_rb sumo64_4wcf sumo64_extra sumo64_extra2 sumo32_train sumo64_val23; do
  echo "$d manifest $(sha256sum "$D/$d/manifest.json" | cut -c1-12)"
done
touch "$D/.seeds-data-complete"
