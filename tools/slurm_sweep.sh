#!/usr/bin/env bash
# A Slurm job array that runs one sweep: each array task runs one shard into its own directory
# (node-local or shared disk alike), then `surgym sweep-merge` and `surgym report` gather them.
#
#   sbatch --array=0-7 tools/slurm_sweep.sh benchmarks/experiments/E5.toml /scratch/$USER/E5
#   # when the array is done (or as a dependent job: sbatch --dependency=afterok:<jobid> ...):
#   build/bin/surgym sweep-merge --out /scratch/$USER/E5 /scratch/$USER/E5.shard*
#   build/bin/surgym report /scratch/$USER/E5
#
# A task that is preempted or hits its time limit gets SIGTERM: its runs save a checkpoint, and
# resubmitting the same array continues them. Each task runs (its CPUs / the sweep's threads per
# run) runs at a time.
#SBATCH --job-name=surgym-sweep
#SBATCH --cpus-per-task=4
#SBATCH --time=24:00:00
#SBATCH --signal=TERM@120
set -euo pipefail
config=${1:?usage: sbatch --array=0-N tools/slurm_sweep.sh CONFIG OUT_PREFIX}
prefix=${2:?usage: sbatch --array=0-N tools/slurm_sweep.sh CONFIG OUT_PREFIX}
surgym=${SURGYM:-build/bin/surgym}
exec "$surgym" sweep "$config" --out "$prefix.shard$SLURM_ARRAY_TASK_ID" \
  --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT"
