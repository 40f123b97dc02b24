#!/bin/bash
# Session 36: the checkout is new (data/ empty). The 98000 training mix again as float16 (the same manifests as
# session 35: 6bd7599dcae0 ul, 2a37729596eb rb, 18de131ff6c2 4wcf, 050dc04937d8 extra, ad8b46a671b0 extra2,
# bc263e5f266f sumo32_train) and the validation sets of seeds 2 and 3 (float32, as before).
set -e
cd /work/main
H=${H:-data/bin36/harness}
O=data/f16
P="--points f16 --frames 600 --jobs 2"
$H generate --scenario unprotected_left --seeds 15-18 $P --out $O/sumo64_ul
$H generate --scenario roundabout --seeds 17-20 $P --out $O/sumo64_rb
$H generate --scenario 4way_stop,car_following --seeds 11,12 $P --out $O/sumo64_4wcf
$H generate --scenario roundabout,highway_merge --seeds 13,14,15,16 $P --out $O/sumo64_extra
$H generate --scenario unprotected_left,dense_grid --seeds 13,14 $P --out $O/sumo64_extra2
$H generate --scenario 4way_stop,unprotected_left,car_following,highway_merge,roundabout,dense_grid --seeds 11,12 --lidar hdl32 $P --out $O/sumo32_train
for d in sumo64_ul sumo64_rb sumo64_4wcf sumo64_extra sumo64_extra2 sumo32_train; do echo "$d $(sha256sum $O/$d/manifest.json | cut -c1-12) $(du -sh $O/$d | cut -f1)"; done
echo "gen36 mix done $(date)"
for s in 2 3; do
  $H generate --scenario 4way_stop,unprotected_left,car_following,highway_merge,roundabout,dense_grid --seeds $s --frames 600 --jobs 2 --out data/sumo64_s$s
done
echo "gen36 done $(date)"
