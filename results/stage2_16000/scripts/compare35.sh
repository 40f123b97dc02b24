#!/bin/bash
# Session 35: the q arm (more queued scenes) against the ctl arm (the same 4000 more iterations on the old mix) and
# the shipped 12000-iteration second stages, over validation seeds 2+3 (12 scenes, 7200 frames), on the
# ground-truth boxes (MODE=oracle, beside const-velocity) or the shipped detector's (MODE=detected).
set -e
cd /work/main
# data/bin35/harness was target/debug/harness at commit d28c7e3 (set H=target/debug/harness to rerun)
H=${H:-data/bin35/harness}
MODE=${MODE:-oracle}
O=${O:-results/creep35/$MODE}
if [ $MODE = oracle ]; then s2=data/val33o/s0; s3=data/val33o_s3/s0; else s2=data/val30; s3=data/val32_s3/s0; fi
runs="--run SpAGNN_q=data/val35/$MODE/s2/q/spagnn+data/val35/$MODE/s3/q/spagnn"
runs="$runs --run SpAGNN_ctl=data/val35/$MODE/s2/ctl/spagnn+data/val35/$MODE/s3/ctl/spagnn"
runs="$runs --run SpAGNN_shipped=$s2/spagnn+$s3/spagnn"
for v in gnn mlp_rroi; do
  any=""
  for arm in q ctl; do
    [ -e data/val35/$MODE/s3/$arm/$v/frames.jsonl ] && { runs="$runs --run ${v}_$arm=data/val35/$MODE/s2/$arm/$v+data/val35/$MODE/s3/$arm/$v"; any=1; }
  done
  [ -n "$any" ] && runs="$runs --run ${v}_shipped=$s2/$v+$s3/$v"
done
[ $MODE = oracle ] && runs="$runs --run const-velocity=data/val34b/s2/const_velocity+data/val34b/s3/const_velocity"
$H compare $runs --all-pairs --out $O "$@"
