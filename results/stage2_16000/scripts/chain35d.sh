#!/bin/bash
# Session 35: the other three second stages (MLP, GNN+G, GNN+R) to 16000 on the old mix (ctl), so all six stand
# at one budget; then their detected-box validations on seeds 2 and 3.
cd /work/main
VARIANTS="mlp gnn_global_boxes gnn_relative_boxes" ARMS=ctl nice -n 10 bash data/train35.sh
MODES=detected VARIANTS="mlp gnn_global_boxes gnn_relative_boxes" ARMS=ctl nice -n 10 bash data/val35b.sh
echo "chain35d done $(date)"
