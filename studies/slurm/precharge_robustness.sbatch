#!/bin/bash
# The precharge robustness study as a Slurm job array of four tasks writing one dataset:
#   sbatch studies/slurm/precharge_robustness.sbatch
# Each task finds its shard from SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_MIN and
# SLURM_ARRAY_TASK_COUNT. Resubmitting (or `scontrol requeue` after a node failure) continues
# the dataset: `--resume` keeps every finished part and redoes the rest. Two minutes before the
# time limit Slurm sends SIGTERM (--signal, to `hydrogas` itself through `exec`): the run stops
# at the next batch, keeps its finished parts and exits 143, rather than being killed mid-part.
#SBATCH --job-name=hydrogas-precharge
#SBATCH --array=0-3
#SBATCH --cpus-per-task=16
#SBATCH --mem=8G
#SBATCH --time=01:00:00
#SBATCH --output=hydrogas-%A_%a.log
#SBATCH --signal=B:TERM@120
set -euo pipefail
STUDY="${HYDROGAS_STUDY:-studies/precharge_robustness.toml}"
OUT="${HYDROGAS_OUT:-results/precharge_robustness/}"
exec hydrogas run "$STUDY" -o "$OUT" --part-runs 256 --resume --threads "${SLURM_CPUS_PER_TASK:-1}"
