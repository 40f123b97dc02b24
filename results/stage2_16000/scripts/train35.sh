#!/bin/bash
# Session 35: does more queued data remove the standing cars' creep? SpAGNN's second stage continued from the
# shipped run's 12000-iteration checkpoint (data/stage30/spagnn_cpu, its own Adam state) for 4000 more iterations,
# two arms, everything else equal:
#   ctl: the 98000 mix (float16 points, data/f16/*)
#   q:   the same plus data/f16/sumo64_q (unprotected_left seeds 25-30, dense_grid 25-28)
# Snapshots every 250; each arm's weights are the mean of 14000, 14250, ..., 16000 (decided before any result).
# VARIANTS picks the second stages (default spagnn), ARMS the arms (default "ctl q").
set -e
cd /work/main
# data/bin35/harness was target/debug/harness at commit d28c7e3 (set H=target/debug/harness to rerun)
H=${H:-data/bin35/harness}
O=data/f16
MIX="--data $O/sumo64_ul --extra-data $O/sumo64_rb --extra-data $O/sumo64_extra --extra-data $O/sumo64_extra2 --extra-data $O/sumo32_train --extra-data $O/sumo64_4wcf"
for v in ${VARIANTS:-spagnn}; do
  for arm in ${ARMS:-ctl q}; do
    extra=""; [ $arm = q ] && extra="--extra-data $O/sumo64_q"
    out=data/exp35/$arm/${v}_cpu
    [ -e data/avg35/$arm/${v}_cpu/model.bpk ] && continue
    [ -e $out ] || { mkdir -p data/exp35/$arm && cp -r data/stage30/${v}_cpu $out; }
    for it in $(seq 12250 250 16000); do
      snap=data/snap35/$arm/$v/$it
      [ -e $snap/model.bpk ] && continue
      $H train $MIX $extra --turn-deg 45 --turn-fraction 0.5 --preset cpu --variant $v --out $out \
        --init-backbone models/spagnn_cpu_98000 --freeze-backbone --iterations $it --schedule 1000,2000 \
        --val-every 0 --val-frames 0 --checkpoint-every 250 --resume
      if [ $it -ge 14000 ]; then mkdir -p $snap.tmp && cp $out/model.bpk $out/config.json $out/state.json $out/grid.json $snap.tmp/ && rm -rf $snap && mv $snap.tmp $snap; fi
    done
    args=""; for it in $(seq 14000 250 16000); do args="$args --checkpoint data/snap35/$arm/$v/$it"; done
    $H average $args --out data/avg35/$arm/${v}_cpu
    echo "done $arm $v $(date)"
  done
done
echo "train35 done $(date)"
