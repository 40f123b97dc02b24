#!/bin/bash
# Session 40: more of the sequences where AP 0.7 is lost (unprotected_left, roundabout; on hdl32 also highway_merge),
# new training seeds 21-26, recorded from 25 s past the warm-up (the first 25 s hold 0-2 actors a frame).
# Then seed 2's and 3's hdl32 validation sets (float32, as the shipped metrics_hdl32.json).
set -e
cd /work/main
H=${H:-data/bin40/harness}
O=data/f16
P="--points f16 --frames 600 --jobs 2 --lead-s 25"
$H generate --scenario unprotected_left,roundabout --seeds 21-26 $P --out $O/sumo64_ulrb_l25
$H generate --scenario unprotected_left,roundabout,highway_merge --seeds 21,22 --lidar hdl32 $P --out $O/sumo32_ulrbhm_l25
for d in sumo64_ulrb_l25 sumo32_ulrbhm_l25; do echo "$d $(sha256sum $O/$d/manifest.json | cut -c1-12) $(du -sh $O/$d | cut -f1)"; done
echo "gen40 mix done $(date)"
for s in 2 3; do
  $H generate --scenario 4way_stop,unprotected_left,car_following,highway_merge,roundabout,dense_grid --seeds $s --frames 600 --jobs 2 --lidar hdl32 --out data/sumo32_s$s
done
echo "gen40 done $(date)"
