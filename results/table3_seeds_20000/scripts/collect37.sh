#!/bin/bash
# Session 37: each seed run's config, state (every command), loss curve, seed-2 metrics and weights' sha256 (the
# 20000 mean and the phase-1 12000 mean) into results/table3_seeds_20000/runs/s<S>/<v>_cpu; the scripts beside.
set -e
cd /work/main
O=results/table3_seeds_20000
for d in data/avgseed37/s*/*_cpu; do
  s=$(basename $(dirname $d)); v=$(basename $d)
  [ -e data/val37/s2/$s/$v/metrics.json ] || continue
  r=$O/runs/$s/$v; mkdir -p $r
  cp $d/config.json $d/grid.json $d/loss_curve.png $d/state.json $r/
  cp data/val37/s2/$s/$v/metrics.json $r/
  (cd $d && sha256sum model.bpk) > $r/model.sha256
  (cd ${d%_cpu}_12000 && sha256sum model.bpk | sed 's/model.bpk/model.bpk (phase 1: the mean of 8000 ... 12000)/') >> $r/model.sha256
done
mkdir -p $O/scripts && cp data/seed37.sh data/compare37.sh data/collect37.sh $O/scripts/
