#!/bin/bash
# Session 36: the six second stages 20000 -> 24000 (a look past the shipped budget, SpAGNN only).
# The session-35 runs' checkpoints (with their Adam state) were lost with the old checkout, so each run starts
# from a copy of the shipped weights (models/<v>_cpu: the mean of snapshots up to 12000) at iteration 12000 with a
# fresh Adam state (train --resume on a checkpoint without optimizer.bpk). Snapshots every 250; the weights are
# the mean of 14000, 14250, ..., 16000 (the rule of session 35, decided before any result).
set -e
cd /work/main
H=${H:-data/bin36/harness}
O=data/f16
MIX="--data $O/sumo64_ul --extra-data $O/sumo64_rb --extra-data $O/sumo64_extra --extra-data $O/sumo64_extra2 --extra-data $O/sumo32_train --extra-data $O/sumo64_4wcf"
for v in ${VARIANTS:-spagnn mlp_rroi gnn gnn_relative_boxes gnn_global_boxes mlp}; do
  src=models/${v}_cpu; [ $v = spagnn ] && src=models/spagnn_stage2_cpu
  out=data/exp36/${v}_cpu
  [ -e data/avg36_24000/${v}_cpu/model.bpk ] && continue
  [ -e $out ] || { mkdir -p data/exp36 && cp -r $src $out; }
  for it in $(seq 20250 250 24000); do
    snap=data/snap36_24000/$v/$it
    [ -e $snap/model.bpk ] && continue
    $H train $MIX --turn-deg 45 --turn-fraction 0.5 --preset cpu --variant $v --out $out \
      --init-backbone models/spagnn_cpu --freeze-backbone --iterations $it --schedule 1000,2000 \
      --val-every 0 --val-frames 0 --checkpoint-every 250 --resume
    if [ $it -ge 22000 ]; then mkdir -p $snap.tmp && cp $out/model.bpk $out/config.json $out/state.json $out/grid.json $snap.tmp/ && rm -rf $snap && mv $snap.tmp $snap; fi
  done
  args=""; for it in $(seq 22000 250 24000); do args="$args --checkpoint data/snap36_24000/$v/$it"; done
  $H average $args --out data/avg36_24000/${v}_cpu
  echo "done $v $(date)"
done
echo "train36c done $(date)"
