#!/bin/bash
# Session 39: the 20000-iteration second stages and the main job's model on the ground-truth boxes, and the
# const-velocity baseline on the same boxes, seeds 2 and 3 (3600 frames each).
set -e
cd /work/main
while pgrep -f val39.sh > /dev/null; do sleep 20; done
H=data/bin39_harness
for vs in 2 3; do
  out=data/val39o/s$vs/const_velocity
  [ -e $out/frames.jsonl ] || { rm -rf $out.tmp; mkdir -p data/val39o/s$vs; $H validate --baseline const-velocity --data data/sumo64_s$vs --val-frames 3600 --out $out.tmp > $out.log 2>&1 && mv $out.tmp $out; echo "done cv s$vs $(date)"; }
done
for r in spagnn_s0:models/spagnn_stage2_cpu spagnn_s1:data/avgseed37/s1/spagnn_cpu spagnn_cpu:models/spagnn_cpu mlp_rroi_s0:models/mlp_rroi_cpu gnn_s0:models/gnn_cpu mlp_rroi_s1:data/avgseed37/s1/mlp_rroi_cpu gnn_s1:data/avgseed37/s1/gnn_cpu; do
  n=${r%%:*}; ck=${r#*:}
  for vs in 2 3; do
    out=data/val39o/s$vs/$n
    [ -e $out/frames.jsonl ] && continue
    rm -rf $out.tmp
    $H validate --checkpoint $ck --data data/sumo64_s$vs --val-frames 3600 --oracle-boxes --out $out.tmp > $out.log 2>&1 && mv $out.tmp $out
    echo "done $n s$vs $(date)"
  done
done
