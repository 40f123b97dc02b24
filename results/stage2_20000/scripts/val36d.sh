#!/bin/bash
# Session 36 (replaces val36.sh and val36c.sh after their first runs, for time): the 16000 means and the shipped
# 12000 weights on seed 2 only, then the 20000 means on seeds 2 and 3 as each run finishes.
cd /work/main
H=${H:-data/bin36/harness}
val() {  # val CHECKPOINT SEED OUT
  [ -e $3/frames.jsonl ] && return
  mkdir -p $(dirname $3)
  nice -n 10 $H validate --checkpoint $1 --data data/sumo64_s$2 --val-frames 3600 --out $3 > $3.log 2>&1
  echo "done $3 $(date)"
}
while pgrep -f "harness validate" > /dev/null; do sleep 10; done
for v in spagnn mlp_rroi gnn gnn_relative_boxes gnn_global_boxes mlp; do
  while ! grep -q "^done $v " data/train36.log; do sleep 20; done
  val data/avg36/${v}_cpu 2 data/val36/avg36/s2/$v
done
for v in spagnn mlp_rroi gnn gnn_relative_boxes gnn_global_boxes mlp; do
  ck=models/${v}_cpu; [ $v = spagnn ] && ck=models/spagnn_stage2_cpu
  val $ck 2 data/val36/shipped/s2/$v
done
for v in spagnn mlp_rroi gnn gnn_relative_boxes gnn_global_boxes mlp; do
  while ! grep -q "^done $v " data/train36b.log 2>/dev/null; do sleep 20; done
  for s in 2 3; do val data/avg36_20000/${v}_cpu $s data/val36/avg36_20000/s$s/$v; done
done
echo "val36d done $(date)"
