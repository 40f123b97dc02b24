#!/bin/bash
cd /work/main
FROM=20000 TO=24000 VARIANTS=spagnn bash data/train36.sh > data/train36c.log 2>&1
for s in 2 3; do data/bin36/harness validate --checkpoint data/avg36_24000/spagnn_cpu --data data/sumo64_s$s --val-frames 3600 --out data/val36/avg36_24000/s$s/spagnn > data/val36_24000_s$s.log 2>&1; done
data/bin36/harness compare --run SpAGNN_24000=data/val36/avg36_24000/s2/spagnn+data/val36/avg36_24000/s3/spagnn --run SpAGNN_20000=data/val36/avg36_20000/s2/spagnn+data/val36/avg36_20000/s3/spagnn --out data/cmp36_24000 > /dev/null 2>&1
echo "chain36c done $(date)"
