#!/bin/bash
# Session 41: scenes the shipped backbone never trained on, for its box refiner: a refiner trained on the
# backbone's own training scenes sees its memorized, too-good boxes (its loss stayed flat over 6000 iterations,
# data/ref41a). All six junction scenarios, new seeds 31-33 on hdl64 and 31 on hdl32, led by 25 s as session 40's.
set -e
cd /work/main
H=${H:-data/ref41/harness}
O=data/f16
P="--points f16 --frames 600 --jobs 2 --lead-s 25"
S=4way_stop,unprotected_left,car_following,highway_merge,roundabout,dense_grid
[ -e $O/sumo64_ref41/manifest.json ] || $H generate --scenario $S --seeds 31-33 $P --out $O/sumo64_ref41
[ -e $O/sumo32_ref41/manifest.json ] || $H generate --scenario $S --seeds 31 --lidar hdl32 $P --out $O/sumo32_ref41
for d in sumo64_ref41 sumo32_ref41; do echo "$d $(sha256sum $O/$d/manifest.json | cut -c1-12) $(du -sh $O/$d | cut -f1)"; done
echo "gen41 done $(date)"
