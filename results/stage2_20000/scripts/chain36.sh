#!/bin/bash
# Session 36: pass 1 (train36.sh, to 16000) then pass 2 (train36b.sh, to 20000).
cd /work/main
while ! grep -q "train36 done" data/train36.log; do sleep 20; done
bash data/train36b.sh > data/train36b.log 2>&1
