#!/bin/bash
# Session 37: the Table III second stages at 20000 iterations as groups of training seeds (seed 0 = the shipped
# weights, seed 1 = data/seed37.sh), on seeds 2 + 3 (7200 frames, 12 scenes), seeds paired; each variant's seed 1
# against its seed 0; the same groups at 95 % recall and on seed 2 alone. O is the output folder.
set -e
cd /work/main
H=${H:-data/bin36/harness}
O=${O:-results/table3_seeds_20000}
declare -A NAME=([spagnn]=SpAGNN [mlp]=MLP [mlp_rroi]=MLP+RRoI [gnn]=GNN [gnn_global_boxes]=GNN+G [gnn_relative_boxes]=GNN+R)
S0=data/val36/avg36_20000
both() { echo "$1/s2/$2+$1/s3/$2"; }
runs=""; runs2=""
for v in spagnn mlp mlp_rroi gnn gnn_global_boxes gnn_relative_boxes; do
  g=$(both $S0 $v); g2=$S0/s2/$v
  for s in ${SEEDS:-1}; do
    if [ -e data/val37/s3/s$s/${v}_cpu/frames.jsonl ]; then
      g="$g,data/val37/s2/s$s/${v}_cpu+data/val37/s3/s$s/${v}_cpu"; g2="$g2,data/val37/s2/s$s/${v}_cpu"
    fi
  done
  runs="$runs --run ${NAME[$v]}=$g"; runs2="$runs2 --run ${NAME[$v]}=$g2"
  for s in ${SEEDS:-1}; do
    [ -e data/val37/s3/s$s/${v}_cpu/frames.jsonl ] || continue
    $H compare --run seed$s=data/val37/s2/s$s/${v}_cpu+data/val37/s3/s$s/${v}_cpu --run seed0=$(both $S0 $v) \
      --out $O/seed${s}_minus_seed0/$v
  done
done
$H compare --paired-seeds $runs --out $O
$H compare --paired-seeds $runs --recall 0.95 --out $O/recall_95
$H compare --paired-seeds $runs2 --out $O/seed2_frames
echo "compare37 done $(date)"
