#!/bin/bash
# Session 42: the from-scratch free-space run's snapshots (data/fs42/snap/IT, train42.sh) on seed 2's 3600 held-out
# frames (hdl64), as the shipped backbones of results/targets/backbone/ were validated. Each snapshot once.
set -e
cd /work/main
H=${H:-data/bin42/harness}
for s in ${SNAPS:-10000 20000 30000 40000 50000 60000 70000 80000 90000}; do
  c=data/fs42/snap/$s; out=data/val42/s2/$s
  [ -e $c/model.bpk ] || continue
  [ -e $out/frames.jsonl ] && continue
  rm -rf $out.tmp; mkdir -p data/val42/s2
  nice -n 5 $H validate --checkpoint $c --data data/sumo64_s2 --val-frames 3600 --out $out.tmp > data/val42/s2/$s.log 2>&1 && mv $out.tmp $out
  echo "val42 $s $(date)"
done
