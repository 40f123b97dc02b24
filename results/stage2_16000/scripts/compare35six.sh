#!/bin/bash
# Session 35: all six second stages at 16000 iterations (ctl arm) against each other and against their shipped
# 12000-iteration weights, on the shipped detector's boxes of seeds 2 + 3.
set -e
cd /work/main
# data/bin35/harness was target/debug/harness at commit d28c7e3 (set H=target/debug/harness to rerun)
H=${H:-data/bin35/harness}
O=${O:-results/stage2_16000/detected_six}
declare -A NAME=([spagnn]=SpAGNN [mlp]=MLP [mlp_rroi]=MLP+RRoI [gnn]=GNN [gnn_global_boxes]=GNN+G [gnn_relative_boxes]=GNN+R)
runs=""
for v in spagnn mlp mlp_rroi gnn gnn_global_boxes gnn_relative_boxes; do
  runs="$runs --run ${NAME[$v]}_16000=data/val35/detected/s2/ctl/$v+data/val35/detected/s3/ctl/$v"
done
for v in spagnn mlp mlp_rroi gnn gnn_global_boxes gnn_relative_boxes; do
  runs="$runs --run ${NAME[$v]}_12000=data/val30/$v+data/val32_s3/s0/$v"
done
$H compare $runs --all-pairs --out $O "$@"
