#!/usr/bin/env bash
# Share one rdaa sweep across N machines with a Slurm job array, then merge.
#
#   sbatch --array=1-8 scripts/slurm_sweep.sh studies/thesis_sweep.rdaa sweep-parts
#   # when all array tasks are done:
#   rdaa merge --out sweep/ sweep-parts/shard-*
#
# Each task computes a deterministic, contiguous slice of the points (--shard K/N), so the
# merged points.csv is byte-for-byte what one machine would write. A task that was killed
# (preemption, time limit) is simply resubmitted: --resume continues its slice.
#SBATCH --job-name=rdaa-sweep
#SBATCH --cpus-per-task=16
#SBATCH --time=02:00:00
#SBATCH --output=rdaa-sweep-%A_%a.log
set -euo pipefail
study=${1:?usage: sbatch --array=1-N slurm_sweep.sh STUDY OUT_DIR}
out=${2:?usage: sbatch --array=1-N slurm_sweep.sh STUDY OUT_DIR}
k=${SLURM_ARRAY_TASK_ID:?run as a Slurm array job}
n=${SLURM_ARRAY_TASK_COUNT:?run as a Slurm array job}
dir="$out/shard-$k"
mkdir -p "$dir"
resume=()
if [[ -f "$dir/points.csv" ]]; then resume=(--resume); fi
exec rdaa sweep "$study" --out "$dir" --shard "$k/$n" --threads "${SLURM_CPUS_PER_TASK:-1}" -q "${resume[@]}"
