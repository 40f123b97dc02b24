#!/bin/bash
# Session 44: the checkout is new again (data/ did not survive the forty-third session's machine restart, and with
# it the from-scratch run at 36000 of its 90000 iterations). Regenerates the whole training mix of train42.sh
# (gen36.sh's six float16 sets and gen40.sh's two) and the four float32 held-out sets, and checks that each
# manifest is the one recorded when the set was first made (models/README); exit 1 on any other manifest.
set -e
cd /work/main
H=${H:-data/bin44/harness}
O=data/f16
A=4way_stop,unprotected_left,car_following,highway_merge,roundabout,dense_grid
P="--points f16 --frames 600 --jobs 2"
gen() { local out=$1; shift; [ -e $out/manifest.json ] || $H generate "$@" --out $out; }
gen $O/sumo64_ul --scenario unprotected_left --seeds 15-18 $P
gen $O/sumo64_rb --scenario roundabout --seeds 17-20 $P
gen $O/sumo64_4wcf --scenario 4way_stop,car_following --seeds 11,12 $P
gen $O/sumo64_extra --scenario roundabout,highway_merge --seeds 13,14,15,16 $P
gen $O/sumo64_extra2 --scenario unprotected_left,dense_grid --seeds 13,14 $P
gen $O/sumo32_train --scenario $A --seeds 11,12 --lidar hdl32 $P
gen $O/sumo64_ulrb_l25 --scenario unprotected_left,roundabout --seeds 21-26 $P --lead-s 25
gen $O/sumo32_ulrbhm_l25 --scenario unprotected_left,roundabout,highway_merge --seeds 21,22 --lidar hdl32 $P --lead-s 25
echo "gen44 mix done $(date)"
for s in 2 3; do
  gen data/sumo64_s$s --scenario $A --seeds $s --frames 600 --jobs 2
  gen data/sumo32_s$s --scenario $A --seeds $s --frames 600 --jobs 2 --lidar hdl32
done
bad=0
while read d want; do
  got=$(sha256sum $d/manifest.json | cut -c1-12)
  if [ "$got" = "$want" ]; then echo "$d $got (as recorded) $(du -sh $d | cut -f1)"; else echo "$d $got, recorded $want"; bad=1; fi
done <<'LIST'
data/f16/sumo64_ul 6bd7599dcae0
data/f16/sumo64_rb 2a37729596eb
data/f16/sumo64_4wcf 18de131ff6c2
data/f16/sumo64_extra 050dc04937d8
data/f16/sumo64_extra2 ad8b46a671b0
data/f16/sumo32_train bc263e5f266f
data/f16/sumo64_ulrb_l25 e757f46a4ea4
data/f16/sumo32_ulrbhm_l25 0ec72cd5dcfb
data/sumo64_s2 dea56d0c6940
data/sumo64_s3 d24a61736a32
data/sumo32_s2 4ae81ae2fd00
data/sumo32_s3 1825952dfd7e
LIST
echo "gen44 done $(date) bad=$bad"
exit $bad
