#!/bin/bash
# Session 37: a Table III second stage trained with `train --seed S` along the shipped 20000-iteration path:
#   phase 1 (sessions 30-32's protocol): iterations 0 -> 12000 from scratch on the frozen backbone, snapshots every
#     250 from 8000, their mean (the shipped seed-0 weights until session 36 are this mean at seed 0);
#   phase 2 (session 36's, shipped): that mean resumed at 12000 with a fresh Adam state (--resume on a checkpoint
#     without optimizer.bpk), on to 20000, snapshots every 250 from 18000, their mean;
#   validated on seeds 2 and 3 (3600 frames each).
# Every step resumes: a finished snapshot or mean is skipped. Usage: RUNS="spagnn:1 gnn:2 ..." bash seed37.sh
set -e
cd /work/main
H=${H:-data/bin36/harness}
O=data/f16
# The frozen backbone: iteration 98000 (models/spagnn_cpu until the fortieth session, kept as models/spagnn_cpu_98000).
BB=${BB:-models/spagnn_cpu_98000}
MIX="--data $O/sumo64_ul --extra-data $O/sumo64_rb --extra-data $O/sumo64_extra --extra-data $O/sumo64_extra2 --extra-data $O/sumo32_train --extra-data $O/sumo64_4wcf"
COMMON="--turn-deg 45 --turn-fraction 0.5 --preset cpu --schedule 1000,2000 --val-every 0 --val-frames 0 --checkpoint-every 250"
snap() { mkdir -p $2.tmp && cp $1/model.bpk $1/config.json $1/state.json $1/grid.json $2.tmp/ && rm -rf $2 && mv $2.tmp $2; }
for r in $RUNS; do
  v=${r%:*}; s=${r#*:}
  W=data/seed37/s$s/$v; SN=data/snapseed37/s$s/$v; A=data/avgseed37/s$s
  # phase 1
  if [ ! -e $A/${v}_12000/model.bpk ]; then
    for it in $(seq 8000 250 12000); do
      [ -e $SN/$it/model.bpk ] && continue
      res=""; [ -e $W/p1/state.json ] && res=--resume
      $H train $MIX $COMMON --variant $v --out $W/p1 --seed $s --init-backbone $BB --freeze-backbone --iterations $it $res
      snap $W/p1 $SN/$it
    done
    args=""; for it in $(seq 8000 250 12000); do args="$args --checkpoint $SN/$it"; done
    $H average $args --out $A/${v}_12000.tmp && rm -rf $A/${v}_12000 && mv $A/${v}_12000.tmp $A/${v}_12000
    echo "phase 1 done $v s$s $(date)"
  fi
  # phase 2
  if [ ! -e $A/${v}_cpu/model.bpk ]; then
    [ -e $W/p2/state.json ] || { mkdir -p $W && cp -r $A/${v}_12000 $W/p2; }
    for it in $(seq 12250 250 20000); do
      [ -e $SN/$it/model.bpk ] && continue
      at=$(grep -m1 -o '"iteration": *[0-9]*' $W/p2/state.json | grep -o '[0-9]*$')
      if [ $at -lt $it ]; then
        $H train $MIX $COMMON --variant $v --out $W/p2 --init-backbone $BB --freeze-backbone --iterations $it --resume
      fi
      if [ $it -ge 18000 ]; then snap $W/p2 $SN/$it; fi
    done
    args=""; for it in $(seq 18000 250 20000); do args="$args --checkpoint $SN/$it"; done
    $H average $args --out $A/${v}_cpu.tmp && rm -rf $A/${v}_cpu && mv $A/${v}_cpu.tmp $A/${v}_cpu
    echo "phase 2 done $v s$s $(date)"
  fi
  for vs in 2 3; do
    out=data/val37/s$vs/s$s/${v}_cpu
    [ -e $out/frames.jsonl ] && continue
    rm -rf $out.tmp; mkdir -p $(dirname $out)
    $H validate --checkpoint $A/${v}_cpu --data data/sumo64_s$vs --val-frames 3600 --out $out.tmp && mv $out.tmp $out
  done
  echo "done $v s$s $(date)"
done
