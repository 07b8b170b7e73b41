#!/bin/bash
# Slurm job array: one array task per shard of a `cmg bench` sweep (docs/bench.md).
#   sbatch --array=1-16 bench/slurm/bench_array.sbatch my_spec.json /shared/sweeps/my_sweep
# Every task writes into its own folder <sweep>/shard-<I> on a file system all nodes share; a
# task that is cancelled or preempted resumes where it stopped when resubmitted (same command).
# When all tasks are done:
#   build/cmg bench report /shared/sweeps/my_sweep/shard-* --out /shared/sweeps/my_sweep/merged
#SBATCH --job-name=cmg-bench
#SBATCH --cpus-per-task=2
#SBATCH --mem=10G
#SBATCH --time=24:00:00
#SBATCH --output=cmg-bench-%A_%a.out
set -euo pipefail
SPEC=${1:?usage: sbatch --array=1-N bench_array.sbatch SPEC SWEEP_DIR}
SWEEP=${2:?usage: sbatch --array=1-N bench_array.sbatch SPEC SWEEP_DIR}
CMG=${CMG:-build/cmg}
N=${SLURM_ARRAY_TASK_COUNT:?run this as a job array (sbatch --array=1-N)}
I=$((SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN + 1))
# Slurm sends SIGTERM at the time limit: the harness stops its runs, keeps the finished ones and
# writes the shard's reports; the next submission resumes.
exec "$CMG" bench run "$SPEC" --shard "$I/$N" --jobs "${SLURM_CPUS_PER_TASK:-1}" \
  --out "$SWEEP/shard-$I"
