#!/bin/bash
# The curves and intervals of results/targets/README.md: `harness curve` over validation folders of this checkout's
# data/ (untracked: made by the commands in models/README.md and in README.md here). Run from the repository root:
#   bash results/targets/regenerate.sh
set -e
H=${H:-target/debug/harness}
T=results/targets

# 1. The detector: every backbone that spagnn_cpu has shipped (its config.json, grid.json, state.json and model.bpk
#    at these commits of models/spagnn_cpu/), validated on seed 2's 3600 held-out frames (hdl64):
#      git show C:models/spagnn_cpu/F > data/bb39/C/F  for F in config.json grid.json state.json model.bpk
#      harness validate --checkpoint data/bb39/C --data data/sumo64_s2 --val-frames 3600 --out data/val39/s2/C
#    98000 is its own validation (data/val36/shipped/s2/spagnn_cpu); 112000, shipped in the fortieth session, is
#    data/ft40/avg's (data/val40.sh: harness validate --checkpoint data/ft40/avg --data data/sumo64_s2 ...).
P=()
for ci in 79a4ad3:4000 3e52735:15943 ab25c78:19768 ae7b919:45549 e59a24a:65633 69bf5d8:83000; do
  P+=(--point "spagnn_cpu@${ci#*:}=data/val39/s2/${ci%:*}")
done
# The forty-second session's backbone trained from scratch with the free-space channel on the fortieth session's
# whole mix (results/targets/scripts/train42.sh), its snapshots validated the same way (val42.sh): a second line.
for it in ${FS42:-$(seq 5000 5000 90000)}; do
  [ -e data/val42/s2/$it/frames.jsonl ] && P+=(--point "from scratch@$it=data/val42/s2/$it")
done
$H curve "${P[@]}" --point spagnn_cpu@98000=data/val36/shipped/s2/spagnn_cpu --point spagnn_cpu@112000=data/val40/avg/sumo64_s2 \
  --x-label "backbone training iterations" --title "spagnn_cpu, seed 2, hdl64" --out $T/backbone

# 2. The second stages' budget on the shipped backbone (seed 0, seed 2's frames): the shipped 12000 weights, the
#    16000 and 20000 means of the thirty-sixth session (results/stage2_20000/scripts/), SpAGNN's 24000 look past it.
V=data/val36
budget() {  # budget OUT FLAGS VARIANT:LABEL ...
  local out=$1 flags=$2; shift 2
  local P=""
  for vl in "$@"; do
    local v=${vl%:*} l=${vl#*:}
    for d in shipped:12000 avg36:16000 avg36_20000:20000; do P="$P --point $l@${d#*:}=$V/${d%:*}/s2/$v"; done
    [ $v = spagnn ] && P="$P --point SpAGNN@24000=$V/avg36_24000/s2/spagnn"
  done
  $H curve $P $flags --title "second stages, seed 2" --out $out
}
budget $T/stage2_budget "" mlp:MLP mlp_rroi:MLP+RRoI gnn:GNN gnn_global_boxes:GNN+G gnn_relative_boxes:GNN+R spagnn:SpAGNN
#    the five RRoI variants alone, each axis fitted to them
budget $T/stage2_budget_rroi --y-fit mlp_rroi:MLP+RRoI gnn:GNN gnn_global_boxes:GNN+G gnn_relative_boxes:GNN+R spagnn:SpAGNN

# 3. The seeds at 20000 (seeds 2 and 3 joined, 7200 frames): each variant's training seeds as one point, drawn at
#    their mean with the spread of its runs; x = the number of seeds, so each line shows how its mean settles.
#    The five RRoI variants (MLP, 74 per mille and 753 cm with two seeds, would flatten them).
P=""
for vl in mlp_rroi:MLP+RRoI gnn:GNN gnn_global_boxes:GNN+G gnn_relative_boxes:GNN+R spagnn:SpAGNN; do
  v=${vl%:*}; l=${vl#*:}
  runs="$V/avg36_20000/s2/$v+$V/avg36_20000/s3/$v"
  P="$P --point $l@1=$runs"
  for s in 1 2; do
    [ -e data/val37/s2/s$s/${v}_cpu/frames.jsonl ] && [ -e data/val37/s3/s$s/${v}_cpu/frames.jsonl ] || continue
    runs="$runs,data/val37/s2/s$s/${v}_cpu+data/val37/s3/s$s/${v}_cpu"
    P="$P --point $l@$((s + 1))=$runs"
  done
done
$H curve $P --y-fit --x-label "training seeds in the mean" --title "at 20000, seeds 2+3" --out $T/stage2_seeds

# 4. On the ground-truth boxes (seeds 2 + 3 joined): the 20000-iteration second stages (training seeds 0 and 1
#    as groups, seeds paired), the main job's spagnn_cpu, and the const-velocity baseline on the same boxes:
#      harness validate --checkpoint CK --data data/sumo64_s{2,3} --val-frames 3600 --oracle-boxes --out data/val39o/s{2,3}/NAME
#      harness validate --baseline const-velocity --data data/sumo64_s{2,3} --val-frames 3600 --out data/val39o/s{2,3}/const_velocity
#    (CK: models/<v>_cpu for seed 0, spagnn: models/spagnn_stage2_cpu; data/avgseed37/s1/<v>_cpu for seed 1);
#    spagnn_cpu is the shipped 112000 (fortieth session), in data/val40o/s{2,3}/spagnn_cpu.
O=data/val39o
j() { echo "$O/s2/$1+$O/s3/$1"; }
cpu=data/val40o/s2/spagnn_cpu+data/val40o/s3/spagnn_cpu
grp() { local g=""; for n in "$@"; do [ -e $O/s3/$n/frames.jsonl ] && g="$g${g:+,}$(j $n)"; done; echo $g; }
$H compare --run SpAGNN=$(grp spagnn_s0 spagnn_s1) --run const-velocity=$(j const_velocity) \
  --run MLP+RRoI=$(grp mlp_rroi_s0 mlp_rroi_s1) --run GNN=$(grp gnn_s0 gnn_s1) --run spagnn_cpu=$cpu \
  --paired-seeds --all-pairs --out $T/true_boxes
for r in 0-0.5 0.5-10 10-25 25-; do
  $H compare --run SpAGNN=$(grp spagnn_s0 spagnn_s1) --run const-velocity=$(j const_velocity) \
    --run MLP+RRoI=$(grp mlp_rroi_s0 mlp_rroi_s1) --run GNN=$(grp gnn_s0 gnn_s1) --run spagnn_cpu=$cpu \
    --paired-seeds --true-speed $r --out $T/true_boxes/true_speed_$r
done
