#!/bin/bash
# Session 36: (1) each variant's budgets on seed 2, paired: the 20000 mean against the 16000 mean and the shipped
# 12000; (2) the six at 20000 on seeds 2 + 3, all pairs; (3) each variant's 20000 against its 12000 on seeds 2 + 3;
# (4) results/table3_compare: SpAGNN's second stage against the others and spagnn_cpu on seed 2 (at 80 % and 95 %
# recall). O is the output folder.
set -e
cd /work/main
H=${H:-data/bin36/harness}
O=${O:-results/stage2_20000}
declare -A NAME=([spagnn]=SpAGNN [mlp]=MLP [mlp_rroi]=MLP+RRoI [gnn]=GNN [gnn_global_boxes]=GNN+G [gnn_relative_boxes]=GNN+R)
for v in spagnn mlp mlp_rroi gnn gnn_global_boxes gnn_relative_boxes; do
  $H compare --run ${NAME[$v]}_20000=data/val36/avg36_20000/s2/$v --run ${NAME[$v]}_16000=data/val36/avg36/s2/$v \
    --run ${NAME[$v]}_12000=data/val36/shipped/s2/$v --out $O/budget_s2/$v
done
runs=""
for v in spagnn mlp mlp_rroi gnn gnn_global_boxes gnn_relative_boxes; do
  runs="$runs --run ${NAME[$v]}=data/val36/avg36_20000/s2/$v+data/val36/avg36_20000/s3/$v"
done
$H compare $runs --all-pairs --out $O/detected_six
for v in spagnn mlp mlp_rroi gnn gnn_global_boxes gnn_relative_boxes; do
  $H compare --run ${NAME[$v]}_20000=data/val36/avg36_20000/s2/$v+data/val36/avg36_20000/s3/$v \
    --run ${NAME[$v]}_12000=data/val36/shipped/s2/$v+data/val36/shipped/s3/$v --out $O/budget_s2s3/$v
done
runs=""
for v in spagnn mlp mlp_rroi gnn gnn_global_boxes gnn_relative_boxes; do runs="$runs --run ${NAME[$v]}=data/val36/avg36_20000/s2/$v"; done
$H compare $runs --run spagnn_cpu=data/val36/shipped/s2/spagnn_cpu --out results/table3_compare
$H compare $runs --run spagnn_cpu=data/val36/shipped/s2/spagnn_cpu --recall 0.95 --out results/table3_compare/recall_95
echo "compare36 done $(date)"
