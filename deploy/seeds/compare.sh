#!/usr/bin/env bash
# After a seed array (run_task.sh): the variants as groups of seeds, compared with `harness compare --paired-seeds`.
# Only the seeds that every variant has finished are used, so the k-th run of every group shares its training seed
# (the pairing's premise); the seeds left out are named. Usage: compare.sh OUT_DIR [extra harness compare args]
# Settings: HARNESS, WORK, VARIANTS as in run_task.sh; BOXES=detected (the default: WORK/val, each model on its
# own detections) or BOXES=oracle (WORK/val_oracle, the second stages on the ground-truth boxes).
set -euo pipefail
die() { echo "compare.sh: $*" >&2; exit 2; }
[ $# -ge 1 ] || die "usage: compare.sh OUT_DIR [harness compare arguments]"
out=$1; shift
H=${HARNESS:-./target/debug/harness}
WORK=${WORK:-data/seeds}
read -r -a variants <<< "${VARIANTS:-spagnn mlp mlp_rroi gnn gnn_global_boxes gnn_relative_boxes}"
case ${BOXES:-detected} in
  detected) V=$WORK/val ;;
  oracle) V=$WORK/val_oracle ;;
  *) die "BOXES='$BOXES' is neither detected nor oracle" ;;
esac
declare -A label=([spagnn]=SpAGNN [mlp]=MLP [mlp_rroi]=MLP+RRoI [gnn]=GNN [gnn_global_boxes]=GNN+G [gnn_relative_boxes]=GNN+R)
[ -d "$V" ] || die "$V does not exist: no task has finished"
complete=() partial=()
for d in $(ls "$V" | grep -E '^s[0-9]+$' | sort -t s -k 2 -n); do
  all=1
  for v in "${variants[@]}"; do [ -e "$V/$d/$v/frames.jsonl" ] || all=0; done
  if [ $all -eq 1 ]; then complete+=("$d"); else partial+=("$d"); fi
done
[ ${#complete[@]} -gt 0 ] || die "no seed has finished every variant (${variants[*]}) under $V"
[ ${#partial[@]} -eq 0 ] || echo "compare.sh: left out, not finished by every variant: ${partial[*]}" >&2
echo "compare.sh: ${#complete[@]} seeds: ${complete[*]}" >&2
runs=()
for v in "${variants[@]}"; do
  dirs=""
  for d in "${complete[@]}"; do dirs="$dirs${dirs:+,}$V/$d/$v"; done
  runs+=(--run "${label[$v]:-$v}=$dirs")
done
"$H" compare "${runs[@]}" --paired-seeds --out "$out" "$@"
