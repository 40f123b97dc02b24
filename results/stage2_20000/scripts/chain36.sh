#!/bin/bash
# Session 36: pass 1 (train36.sh, to 16000) then pass 2 (train36.sh again, to 20000).
cd /work/main
while ! grep -q "train36 12000 -> 16000 done" data/train36.log; do sleep 20; done
FROM=16000 TO=20000 bash data/train36.sh > data/train36b.log 2>&1
