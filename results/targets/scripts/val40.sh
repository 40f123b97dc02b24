#!/bin/bash
# Session 40: the fine-tuned backbone's mean (data/ft40/avg) on the four held-out sets, 3600 frames each.
set -e
cd /work/main
H=${H:-data/bin40/harness}
C=${C:-data/ft40/avg}; N=${N:-avg}
for d in sumo64_s2 sumo64_s3 sumo32_s2 sumo32_s3; do
  out=data/val40/$N/$d
  [ -e $out/frames.jsonl ] && continue
  rm -rf $out.tmp; mkdir -p data/val40/$N
  $H validate --checkpoint $C --data data/$d --val-frames 3600 --out $out.tmp > $out.log 2>&1 && mv $out.tmp $out
  echo "val40 $N $d $(date)"
done
