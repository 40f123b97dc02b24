#!/bin/bash
# The full benchmark suite (suites/benchmark_full.toml) as a Slurm job array: 8 shards, task K runs `harness sweep --shard K/8`
# (K = SLURM_ARRAY_TASK_ID). Submit from the repository root on a shared filesystem:
#   sbatch deploy/slurm/sweep.sbatch
# then merge:
#   ./target/debug/harness merge results/benchmark_full/summary.shard-*-of-8.json --out results/benchmark_full
#SBATCH --job-name=interplay-sweep
#SBATCH --array=0-7
#SBATCH --cpus-per-task=2
#SBATCH --mem=8G
#SBATCH --time=04:00:00
#SBATCH --output=results/slurm-%A_%a.log
set -euo pipefail
./target/debug/harness sweep --suite suites/benchmark_full.toml --shard "${SLURM_ARRAY_TASK_ID}/8" --results results --resume --jobs 2
