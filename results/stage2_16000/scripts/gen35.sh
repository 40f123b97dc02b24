#!/bin/bash
# Session 35: the 98000 training mix again, with float16 points (generate --points f16), and the new queued
# scenes: unprotected_left seeds 25-30 and dense_grid 25-28 (no training or evaluation set used them).
set -e
cd /work/main
# data/bin35/harness was target/debug/harness at commit d28c7e3 (set H=target/debug/harness to rerun)
H=data/bin35/harness
O=data/f16
P="--points f16 --frames 600 --jobs 2"
$H generate --scenario unprotected_left --seeds 25-30 $P --out $O/sumo64_q
$H generate --scenario dense_grid --seeds 25-28 $P --out $O/sumo64_q
$H generate --scenario unprotected_left --seeds 15-18 $P --out $O/sumo64_ul
$H generate --scenario roundabout --seeds 17-20 $P --out $O/sumo64_rb
$H generate --scenario 4way_stop,car_following --seeds 11,12 $P --out $O/sumo64_4wcf
$H generate --scenario roundabout,highway_merge --seeds 13,14,15,16 $P --out $O/sumo64_extra
$H generate --scenario unprotected_left,dense_grid --seeds 13,14 $P --out $O/sumo64_extra2
$H generate --scenario 4way_stop,unprotected_left,car_following,highway_merge,roundabout,dense_grid --seeds 11,12 --lidar hdl32 $P --out $O/sumo32_train
for d in sumo64_q sumo64_ul sumo64_rb sumo64_4wcf sumo64_extra sumo64_extra2 sumo32_train; do echo "$d $(sha256sum $O/$d/manifest.json | cut -c1-12) $(du -sh $O/$d | cut -f1)"; done
echo "gen35 done $(date)"
