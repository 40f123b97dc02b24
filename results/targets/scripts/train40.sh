#!/bin/bash
# Session 40: the shipped 98000 backbone fine-tuned on the 98000 mix plus session 40's sequences (led by 25 s):
# lr 1.5e-5 to 106000, 5e-6 to 112000 (the 98000 run's two rates), snapshots every 1000 from 108000, their mean.
# Resumes: a finished snapshot is skipped; the run folder carries state.json and optimizer.bpk.
set -e
cd /work/main
H=${H:-data/bin40/harness}
O=data/f16
MIX="--data $O/sumo64_ul --extra-data $O/sumo64_rb --extra-data $O/sumo64_extra --extra-data $O/sumo64_extra2 --extra-data $O/sumo32_train --extra-data $O/sumo64_4wcf --extra-data $O/sumo64_ulrb_l25 --extra-data $O/sumo32_ulrbhm_l25"
COMMON="--preset cpu --variant spagnn --val-every 0 --val-frames 0 --checkpoint-every 250 --turn-deg 45 --turn-fraction 0.5"
W=data/ft40/run; SN=data/ft40/snap
snap() { mkdir -p $2.tmp && cp $1/model.bpk $1/config.json $1/state.json $1/grid.json $2.tmp/ && rm -rf $2 && mv $2.tmp $2; }
[ -e $W/state.json ] || { mkdir -p data/ft40 && cp -r models/spagnn_cpu_98000 $W; }
at() { grep -m1 -o '"iteration": *[0-9]*' $W/state.json | grep -o '[0-9]*$'; }
for it in $(seq 99000 1000 112000); do
  [ -e $SN/$it/model.bpk ] && continue
  lr=1.5e-5; [ $it -gt 106000 ] && lr=5e-6
  if [ $(at) -lt $it ]; then
    $H train $MIX $COMMON --out $W --iterations $it --resume --base-lr $lr
  fi
  if [ $it -ge 108000 ]; then snap $W $SN/$it; fi
  echo "at $it $(date)"
done
args=""; for it in $(seq 108000 1000 112000); do args="$args --checkpoint $SN/$it"; done
[ -e data/ft40/avg/model.bpk ] || { $H average $args --out data/ft40/avg.tmp && mv data/ft40/avg.tmp data/ft40/avg; }
echo "train40 done $(date)"
