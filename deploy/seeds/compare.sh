#!/usr/bin/env bash
# After a seed array (run_task.sh): the variants as groups of seeds, compared with `harness compare --paired-seeds`.
# Only the seeds that every variant has finished are used, so the k-th run of every group shares its training seed
# (the pairing's premise); the seeds left out are named. Usage: compare.sh OUT_DIR [extra harness compare args]
# Settings: HARNESS, WORK, VARIANTS as in run_task.sh; BOXES=detected (the default: WORK/val, each model on its
# own detections) or BOXES=oracle (WORK/val_oracle, the second stages on the ground-truth boxes; with it, the
# const-velocity baseline on the same boxes, `validate --baseline const-velocity` of run_task.sh's VAL_DATA and
# VAL_ARGS, is made once into WORK/val_oracle/const_velocity and compared too; CV_BASELINE=0 leaves it out).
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
if [ "$V" = "$WORK/val_oracle" ] && [ "${CV_BASELINE:-1}" = 1 ]; then
  cv=$V/const_velocity
  if [ ! -e "$cv/frames.jsonl" ]; then
    read -r -a val_args <<< "${VAL_ARGS---val-frames 7200}"
    rm -rf "$cv.tmp"
    "$H" validate --baseline const-velocity --data "${VAL_DATA:-${DATA:-data}/sumo64_val23}" ${val_args[@]+"${val_args[@]}"} --out "$cv.tmp"
    mv "$cv.tmp" "$cv"
  fi
  runs+=(--run "const-velocity=$cv")
fi
"$H" compare "${runs[@]}" --paired-seeds --out "$out" "$@"
