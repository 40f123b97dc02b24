#!/bin/bash
# Session 42: the from-scratch free-space run's snapshots (data/fs42/snap/IT, train42.sh) on seed 2's 3600 held-out
# frames (hdl64), as the shipped backbones of results/targets/backbone/ were validated; SETS="sumo64_s3 ..." on the
# other held-out sets (data/val42/<set>/<snapshot>). Each snapshot once a set.
set -e
cd /work/main
H=${H:-data/bin42/harness}
for set in ${SETS:-sumo64_s2}; do
  v=data/val42/$set; [ $set = sumo64_s2 ] && v=data/val42/s2
  for s in ${SNAPS:-10000 20000 30000 40000 50000 60000 70000 80000 90000}; do
    c=data/fs42/snap/$s; out=$v/$s
    [ -e $c/model.bpk ] || continue
    [ -e $out/frames.jsonl ] && continue
    rm -rf $out.tmp; mkdir -p $v
    nice -n 5 $H validate --checkpoint $c --data data/$set --val-frames 3600 --out $out.tmp > $v/$s.log 2>&1 && mv $out.tmp $out
    echo "val42 $set $s $(date)"
  done
done
