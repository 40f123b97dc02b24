#!/bin/bash
# Session 43, for when train42.sh has finished: the from-scratch free-space run's final model (data/fs42/avg, the
# mean of snapshots 86000 ... 90000) on the four held-out sets (3600 frames each, data/val42/avg/<set>), judged by
# rule42.txt (rule41.py on data/val42/avg: the rule is the forty-first session's, unchanged). Only if the rule holds: 112000 is kept as models/spagnn_cpu_112000, data/fs42/avg becomes
# models/spagnn_cpu with its held-out read-outs (seed 2: hdl64 as the plain names, hdl32 as *_hdl32), and what
# depends on the main job's model is run again (the CI baseline, results/benchmark_main, results/ego; the old
# sweep outputs moved to data/ship42_old first, since a sweep does not overwrite a run). It commits nothing: read
# the diffs, then write models/README and commit.
set -e
cd /work/main
H=${H:-data/bin42/harness}
A=data/fs42/avg
[ -e $A/model.bpk ] || { echo "ship42: no $A yet (train42.sh has not finished)"; exit 1; }
for d in sumo64_s2 sumo64_s3 sumo32_s2 sumo32_s3; do
  out=data/val42/avg/$d
  [ -e $out/frames.jsonl ] && continue
  rm -rf $out.tmp; mkdir -p data/val42/avg
  $H validate --checkpoint $A --data data/$d --val-frames 3600 --out $out.tmp > $out.log 2>&1 && mv $out.tmp $out
  echo "ship42: validated $d $(date)"
done
if ! python3 results/targets/scripts/rule41.py data/val42/avg; then echo "ship42: the rule does not hold; not shipped"; exit 2; fi
[ "${VALIDATE_ONLY:-0}" = 1 ] && exit 0

M=models/spagnn_cpu
if [ ! -e models/spagnn_cpu_112000/model.bpk ]; then
  mkdir -p models/spagnn_cpu_112000.tmp && cp $M/* models/spagnn_cpu_112000.tmp/ && mv models/spagnn_cpu_112000.tmp models/spagnn_cpu_112000
fi
cp $A/model.bpk $A/config.json $A/state.json $A/grid.json $A/loss_curve.png $M/
for f in metrics box_errors detection_by_points detection_by_sequence; do
  cp data/val42/avg/sumo64_s2/$f.json $M/$f.json
  cp data/val42/avg/sumo32_s2/$f.json $M/${f}_hdl32.json
done
mkdir -p data/ship42_old
[ -e results/ci ] && mv results/ci data/ship42_old/ci.$(date +%s)
$H sweep --suite ci --jobs 2 --baseline results/baselines/ci.json || true   # it fails where the spagnn rows moved
cp results/ci/summary.json results/baselines/ci.json
mv results/benchmark_main data/ship42_old/benchmark_main.$(date +%s)
$H sweep --suite suites/benchmark_main.toml --jobs 2
mv results/ego data/ship42_old/ego.$(date +%s)
$H sweep --suite ego --jobs 2
echo "ship42: done $(date); now git diff, models/README, BENCHMARK-independent rows (results/BENCHMARK.md uses spagnn_stage2_cpu)"
