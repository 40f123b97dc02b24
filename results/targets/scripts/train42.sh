#!/bin/bash
# Session 42: a `cpu` backbone trained FROM SCRATCH with the free-space input channel (`train --free-space`), on
# the fortieth session's whole mix (the eight float16 sets that 112000 finished on), so that its first layers grow
# up with the channel (twenty-fifth session: a fine-tune left the channel's weights at a random walk's size).
# Spans several sessions: 1000-iteration chunks, each resumed bit for bit; a killed chunk resumes from its last
# checkpoint (every 250 iterations, and on SIGTERM).
# Schedule, fixed before the run (batch 2; lr = base x 2):
#   0-40000 base 2.5e-4 (the cpu preset's), 40000-60000 5e-5, 60000-80000 1.5e-5, 80000-90000 5e-6;
#   box term x10 from the start (--loss-weights 1,10,1, as every shipped backbone since 19768);
#   scheduled sampling at the preset's 1500, 3000; turned scenes as 112000 (45 deg, half the samples);
#   "vote_iou": 0.7 in config.json's detect section after the first chunk (the shipped detector's; scheduled
#   sampling then draws its detections as inference decodes them);
#   snapshots every 5000, and every 1000 from 40000 (for validating along the way), the final model the mean of 86000 ... 90000.
# Session 46: machine restarts wipe data/ (sessions 43, 44 and 45 each lost the run), so the run's whole resumable
# state (weights, Adam state, state.json, config, grid) is also kept in git under results/targets/fs42_run: after a
# chunk, if data/fs42/save exists, the run dir is copied there (then committed by hand); on start, a committed
# state further on than data/fs42/run is copied back and the run resumes from it, bit for bit.
set -e
cd /work/main
H=${H:-data/bin42/harness}
O=data/f16
MIX="--data $O/sumo64_ul --extra-data $O/sumo64_rb --extra-data $O/sumo64_extra --extra-data $O/sumo64_extra2 --extra-data $O/sumo32_train --extra-data $O/sumo64_4wcf --extra-data $O/sumo64_ulrb_l25 --extra-data $O/sumo32_ulrbhm_l25"
COMMON="--preset cpu --variant spagnn --val-every 0 --val-frames 0 --checkpoint-every 250 --turn-deg 45 --turn-fraction 0.5 --free-space"
W=data/fs42/run; SN=data/fs42/snap
END=${END:-90000}
snap() { mkdir -p $2.tmp && cp $1/model.bpk $1/config.json $1/state.json $1/grid.json $2.tmp/ && rm -rf $2 && mv $2.tmp $2; }
at() { local d=${1:-$W}; [ -e $d/state.json ] && grep -m1 -o '"iteration": *[0-9]*' $d/state.json | grep -o '[0-9]*$' || echo 0; }
C=results/targets/fs42_run
FILES="model.bpk optimizer.bpk state.json config.json grid.json"
mkdir -p data/fs42
if [ $(at $C) -gt $(at) ]; then
  echo "resuming from the committed state at $(at $C) ($C)"
  rm -rf $W.tmp && mkdir -p $W.tmp && for f in $FILES; do cp $C/$f $W.tmp/; done && rm -rf $W && mv $W.tmp $W
fi
for it in $(seq 1000 1000 $END); do
  [ -e $SN/$it/model.bpk ] && continue
  now=$(at)
  # a restored run is already past this chunk, and its snapshot went with the machine
  [ $now -gt $it ] && continue
  if [ $now -lt $it ]; then
    if [ -e $W/state.json ]; then
      lr=2.5e-4; [ $it -gt 40000 ] && lr=5e-5; [ $it -gt 60000 ] && lr=1.5e-5; [ $it -gt 80000 ] && lr=5e-6
      $H train $MIX $COMMON --out $W --iterations $it --resume --base-lr $lr
    else
      $H train $MIX $COMMON --out $W --iterations $it --loss-weights 1,10,1 --seed 0
    fi
  fi
  python3 - $W/config.json <<'PY'
import json, os, sys
p = sys.argv[1]; c = json.load(open(p))
if c["detect"].get("vote_iou") is None:
    c["detect"]["vote_iou"] = 0.7
    open(p + ".tmp", "w").write(json.dumps(c, indent=2)); os.replace(p + ".tmp", p)
PY
  if [ $it -ge 40000 ] || [ $((it % 5000)) -eq 0 ]; then snap $W $SN/$it; fi
  if [ -e data/fs42/save ]; then
    rm -rf $C.tmp && mkdir -p $C.tmp && for f in $FILES; do cp $W/$f $C.tmp/; done
    (cd $C.tmp && sha256sum $FILES > SHA256SUMS) && rm -rf $C && mv $C.tmp $C && rm -f data/fs42/save
    echo "saved $it to $C"
  fi
  echo "at $it $(date)"
done
args=""; for it in $(seq 86000 1000 90000); do args="$args --checkpoint $SN/$it"; done
if [ $END -ge 90000 ] && [ ! -e data/fs42/avg/model.bpk ]; then $H average $args --out data/fs42/avg.tmp && mv data/fs42/avg.tmp data/fs42/avg; fi
echo "train42 done $(date)"
