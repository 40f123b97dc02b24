#!/bin/bash
# Session 36: after val36e.sh: the shipped 12000 weights on seed 3 too, for the paired 20000 - 12000 over seeds 2 + 3.
cd /work/main
while ! grep -q "val36e done" data/val36e.log; do sleep 10; done
for v in spagnn mlp_rroi gnn gnn_relative_boxes gnn_global_boxes mlp; do
  ck=data/shipped12000/${v}_cpu   # the 12000 weights, restored from git (1f5325a)
  out=data/val36/shipped/s3/$v; mkdir -p $(dirname $out)
  [ -e $out/frames.jsonl ] || data/bin36/harness validate --checkpoint $ck --data data/sumo64_s3 --val-frames 3600 --out $out > $out.log 2>&1
  echo "done $out $(date)"
done
echo "val36f done $(date)"
