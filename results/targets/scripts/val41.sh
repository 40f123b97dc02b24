#!/bin/bash
# Session 41: the refined 112000 (data/ref41/avg) on the four held-out sets, 3600 frames each.
set -e
cd /work/main
H=${H:-data/ref41/harness}
C=${C:-data/ref41/avg}; N=${N:-avg}
for d in sumo64_s2 sumo64_s3 sumo32_s2 sumo32_s3; do
  out=data/val41/$N/$d
  [ -e $out/frames.jsonl ] && continue
  rm -rf $out.tmp; mkdir -p data/val41/$N
  $H validate --checkpoint $C --data data/$d --val-frames 3600 --out $out.tmp > $out.log 2>&1 && mv $out.tmp $out
  echo "val41 $N $d $(date)"
done
