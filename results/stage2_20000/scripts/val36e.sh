#!/bin/bash
# Session 36: after val36d.sh: the end-to-end spagnn_cpu on seed 2 (for results/table3_compare).
cd /work/main
while ! grep -q "val36d done" data/val36d.log; do sleep 20; done
out=data/val36/shipped/s2/spagnn_cpu
[ -e $out/frames.jsonl ] || data/bin36/harness validate --checkpoint models/spagnn_cpu --data data/sumo64_s2 --val-frames 3600 --out $out > $out.log 2>&1
echo "val36e done $(date)"
