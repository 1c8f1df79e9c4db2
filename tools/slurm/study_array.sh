#!/usr/bin/env bash
# One shard of a rolab study per Slurm array task.
#
#   sbatch --array=1-N tools/slurm/study_array.sh STUDY.yaml [OUT] [rolab study options...]
#
# Array task K runs
#   rolab study STUDY.yaml --out OUT/sK --shard K/N --jobs C --no-plots
# with OUT = studies by default, N = the array's highest task id (SLURM_ARRAY_TASK_MAX; export
# ROLAB_SHARDS=N to run single tasks again with --array=K) and C = SLURM_CPUS_PER_TASK when the job
# asks for --cpus-per-task, otherwise 1 (what Slurm allocates to a task that does not ask).
# The shards skip plots (they see a slice of the runs); the merge plots the whole study.
#
# Paths are relative to the folder sbatch is called in (the job starts there), which every node must
# see: a shared working folder. The binary is build/bin/rolab there unless ROLAB names another one.
# When the array is done, tools/slurm/merge.sh N [OUT] writes OUT/all; as a job that waits for it:
#
#   jid=$(sbatch --parsable --array=1-8 tools/slurm/study_array.sh study.yaml)
#   sbatch --dependency=afterok:$jid --kill-on-invalid-dep=yes tools/slurm/merge.sh 8
#
# A shard that was interrupted resumes where it stopped when its task is submitted again.
#SBATCH --job-name=rolab-study
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail

if [ $# -lt 1 ]; then
  echo "usage: sbatch --array=1-N $0 STUDY.yaml [OUT] [rolab study options...]" >&2
  exit 2
fi
study=$1
out=${2:-studies}
shift $(($# >= 2 ? 2 : 1))
if [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
  echo "study_array.sh: SLURM_ARRAY_TASK_ID is not set; submit with sbatch --array=1-N" >&2
  exit 2
fi
task=$SLURM_ARRAY_TASK_ID
shards=${ROLAB_SHARDS:-${SLURM_ARRAY_TASK_MAX:-}}
if [ -z "$shards" ] || [ "$task" -lt 1 ] || [ "$task" -gt "$shards" ]; then
  echo "study_array.sh: task $task is not a shard of 1..${shards:-?}; number the array from 1 (--array=1-N)" >&2
  exit 2
fi
rolab=${ROLAB:-build/bin/rolab}
jobs=${SLURM_CPUS_PER_TASK:-1}
cmd=("$rolab" study "$study" --out "$out/s$task" --shard "$task/$shards" --jobs "$jobs" --no-plots "$@")
echo "study_array.sh: task $task of $shards on $(hostname -s) in $PWD: ${cmd[*]}" >&2
exec "${cmd[@]}"
