#!/bin/bash
# The Table III seed array (deploy/seeds/run_task.sh): 6 variants x 20 training seeds = 120 tasks, task K = variant
# K % 6 with seed K / 6, about 40 min each on 2 cores (20000 iterations at 0.08-0.11 s, a 6 min validation). The first
# task to start generates the data (deploy/seeds/data.sh, 38 GB, under a lock; the others wait on it). Submit from
# the repository root on a shared filesystem, then compare once all are done:
#   jid=$(sbatch --parsable deploy/slurm/seeds.sbatch)
#   sbatch --dependency=afterany:$jid --wrap 'deploy/seeds/compare.sh results/table3_seeds_array'
# `--requeue` is safe: on preemption `harness train` saves (SIGTERM) and the requeued task resumes from there.
# --signal: SIGTERM 2 min before the time limit, to the batch shell, which is run_task.sh itself (exec), and it
# passes it on. compare.sh uses the seeds every variant finished, so it can run after failed tasks too
# (afterany). SEEDS here and --array must agree (6 x SEEDS - 1).
#SBATCH --job-name=interplay-seeds
#SBATCH --array=0-119
#SBATCH --cpus-per-task=2
#SBATCH --mem=6G
#SBATCH --time=02:00:00
#SBATCH --requeue
#SBATCH --signal=B:TERM@120
#SBATCH --output=results/slurm-seeds-%A_%a.log
set -euo pipefail
export SEEDS=20
exec deploy/seeds/run_task.sh "${SLURM_ARRAY_TASK_ID}"
