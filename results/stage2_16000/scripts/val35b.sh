#!/bin/bash
# Session 35: the two arms of data/train35.sh on validation seeds 2 and 3 (all 3600 frames each), on the
# ground-truth boxes (--oracle-boxes) first, then on the shipped detector's boxes. Waits for each arm's weights.
set -e
cd /work/main
# data/bin35/harness was target/debug/harness at commit d28c7e3 (set H=target/debug/harness to rerun)
H=${H:-data/bin35/harness}
for v in ${VARIANTS:-spagnn}; do
  for mode in ${MODES:-oracle detected}; do
    for arm in ${ARMS:-ctl q}; do
      ck=data/avg35/$arm/${v}_cpu
      while [ ! -e $ck/model.bpk ]; do sleep 20; done
      flag=""; [ $mode = oracle ] && flag="--oracle-boxes"
      for s in 2 3; do
        out=data/val35/$mode/s$s/$arm/$v
        mkdir -p $(dirname $out)
        [ -e $out/frames.jsonl ] || $H validate --checkpoint $ck --data data/sumo64_s$s --val-frames 3600 $flag --out $out > $out.log 2>&1
        echo "done $mode s$s $arm $v $(date)"
      done
    done
  done
done
echo "val35 done $(date)"
