#!/bin/bash
# Session 36: each new second stage on the shipped detector's boxes of seeds 2 and 3 (all 3600 frames each), as
# it appears. AVG picks the weights (avg36: 16000; avg36_20000: 20000).
cd /work/main
H=${H:-data/bin36/harness}
A=${AVG:-avg36}
for v in ${VARIANTS:-spagnn mlp_rroi gnn gnn_relative_boxes gnn_global_boxes mlp}; do
  ck=data/$A/${v}_cpu
  while [ ! -e $ck/model.bpk ]; do sleep 20; done
  for s in 2 3; do
    out=data/val36/$A/s$s/$v
    mkdir -p $(dirname $out)
    [ -e $out/frames.jsonl ] || $H validate --checkpoint $ck --data data/sumo64_s$s --val-frames 3600 --out $out > $out.log 2>&1
    echo "done $A s$s $v $(date)"
  done
done
echo "val36 $A done $(date)"
