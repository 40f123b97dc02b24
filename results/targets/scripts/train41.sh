#!/bin/bash
# Session 41: a box refiner (spagnn/src/refine.rs) on the shipped 112000, trained alone (backbone, header and
# second stage frozen) on gen41.sh's scenes, which the backbone never trained on (on its own training mix the
# refiner's loss stayed flat: it saw memorized boxes). lr 1e-3 to 120000, 3e-4 to 124000, 1e-4 to 126000;
# snapshots every 2000, then every 1000 from 122000; the mean of 122000 ... 124000 (one rate: `average` refuses
# checkpoints whose config.json differ, and the rate is in it). No turned scenes: the
# refiner reads each box's azimuth about the LiDAR, which fixes when the spin scanned it, and a turned scene
# would break that tie. (The first try, without the LiDAR's place among its inputs and with half the scenes
# turned, learned nothing in 8000 iterations: data/ref41b, 600 frames of seed 2, AP 0.7 0.857 against 0.858.
# The second, with them and unturned, trained on every detection scoring >= 0.1 at IoU >= 0.3, did no better,
# and lengthened the length bias: data/ref41c, 118000, AP 0.7 0.8576. This, the third, learns from detections
# scoring >= 0.5 at IoU >= 0.5, the new defaults.) Resumes: a finished snapshot is skipped; the run folder carries state.json and
# optimizer.bpk.
set -e
cd /work/main
H=${H:-target/debug/harness}
O=data/f16
MIX="--data $O/sumo64_ref41 --extra-data $O/sumo32_ref41"
COMMON="--preset cpu --variant spagnn --val-every 0 --val-frames 0 --checkpoint-every 500"
W=data/ref41/run; SN=data/ref41/snap
snap() { mkdir -p $2.tmp && cp $1/model.bpk $1/config.json $1/state.json $1/grid.json $2.tmp/ && rm -rf $2 && mv $2.tmp $2; }
[ -e $W/state.json ] || { mkdir -p data/ref41 && $H add-refiner --checkpoint models/spagnn_cpu --out $W; }
at() { grep -m1 -o '"iteration": *[0-9]*' $W/state.json | grep -o '[0-9]*$'; }
for it in $(seq 113000 1000 126000); do
  [ -e $SN/$it/model.bpk ] && continue
  lr=5e-4; [ $it -gt 120000 ] && lr=1.5e-4; [ $it -gt 124000 ] && lr=5e-5
  if [ $(at) -lt $it ]; then
    $H train $MIX $COMMON --out $W --iterations $it --resume --base-lr $lr
  fi
  if [ $it -ge 122000 ] || [ $((it % 2000)) -eq 0 ]; then snap $W $SN/$it; fi
  echo "at $it $(date)"
done
args=""; for it in $(seq 122000 1000 124000); do args="$args --checkpoint $SN/$it"; done
[ -e data/ref41/avg/model.bpk ] || { $H average $args --out data/ref41/avg.tmp && mv data/ref41/avg.tmp data/ref41/avg; }
echo "train41 done $(date)"
