#!/bin/bash
# Session 36: the six second stages continued on the 98000 mix (float16) from FROM to TO iterations (defaults
# 12000 -> 16000). The session-35 checkpoints were lost with the old checkout, so a variant's first run starts from
# a copy of its shipped weights (models/<v>_cpu: the mean of snapshots up to 12000) at iteration 12000 with a fresh
# Adam state (train --resume on a checkpoint without optimizer.bpk); later passes go on from data/exp36 with its
# Adam state. Snapshots every 250 over the last half of the pass; the weights are their mean (the rule of session
# 35, decided before any result). The passes that ran (each logged to data/train36{,b,c}.log):
#   bash train36.sh                                      # 12000 -> 16000: data/avg36 (the 16000 check)
#   FROM=16000 TO=20000 bash train36.sh                  # -> data/avg36_20000 (shipped)
#   FROM=20000 TO=24000 VARIANTS=spagnn bash train36.sh  # -> data/avg36_24000 (a look past the budget)
set -e
cd /work/main
H=${H:-data/bin36/harness}
FROM=${FROM:-12000}; TO=${TO:-16000}
SUF=""; [ $TO != 16000 ] && SUF=_$TO          # data/{snap36,avg36}$SUF
HALF=$(( (FROM + TO) / 2 ))
O=data/f16
MIX="--data $O/sumo64_ul --extra-data $O/sumo64_rb --extra-data $O/sumo64_extra --extra-data $O/sumo64_extra2 --extra-data $O/sumo32_train --extra-data $O/sumo64_4wcf"
for v in ${VARIANTS:-spagnn mlp_rroi gnn gnn_relative_boxes gnn_global_boxes mlp}; do
  src=models/${v}_cpu; [ $v = spagnn ] && src=models/spagnn_stage2_cpu
  out=data/exp36/${v}_cpu
  [ -e data/avg36$SUF/${v}_cpu/model.bpk ] && continue
  [ -e $out ] || { mkdir -p data/exp36 && cp -r $src $out; }
  for it in $(seq $((FROM + 250)) 250 $TO); do
    snap=data/snap36$SUF/$v/$it
    [ -e $snap/model.bpk ] && continue
    $H train $MIX --turn-deg 45 --turn-fraction 0.5 --preset cpu --variant $v --out $out \
      --init-backbone models/spagnn_cpu_98000 --freeze-backbone --iterations $it --schedule 1000,2000 \
      --val-every 0 --val-frames 0 --checkpoint-every 250 --resume
    if [ $it -ge $HALF ]; then mkdir -p $snap.tmp && cp $out/model.bpk $out/config.json $out/state.json $out/grid.json $snap.tmp/ && rm -rf $snap && mv $snap.tmp $snap; fi
  done
  args=""; for it in $(seq $HALF 250 $TO); do args="$args --checkpoint data/snap36$SUF/$v/$it"; done
  $H average $args --out data/avg36$SUF/${v}_cpu
  echo "done $v $(date)"
done
echo "train36 $FROM -> $TO done $(date)"
