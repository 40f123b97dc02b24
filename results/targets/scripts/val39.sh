#!/bin/bash
# Session 39: each shipped spagnn_cpu backbone (checkpoints from git history, data/bb39/<commit>) on seed 2's 3600 frames.
set -e
cd /work/main
for c in 79a4ad3 3e52735 ab25c78 ae7b919 e59a24a 69bf5d8; do
  out=data/val39/s2/$c
  [ -e $out/frames.jsonl ] && continue
  rm -rf $out.tmp; mkdir -p data/val39/s2
  data/bin39_harness validate --checkpoint data/bb39/$c --data data/sumo64_s2 --val-frames 3600 --out $out.tmp > $out.log 2>&1 && mv $out.tmp $out
  echo "done $c $(date)"
done
