#!/usr/bin/env bash
# The merge after an array of tools/slurm/study_array.sh: the N shard folders into OUT/all.
#
#   tools/slurm/merge.sh N [OUT] [rolab merge options...]      # rolab merge OUT/s1 ... OUT/sN --out OUT/all
#   sbatch --dependency=afterok:JOBID --kill-on-invalid-dep=yes tools/slurm/merge.sh N [OUT]
#
# OUT is studies by default, relative to the working folder (the one sbatch is called in); the binary
# is build/bin/rolab there unless ROLAB names another one. The shards are listed 1..N, not globbed, so
# a folder left from an earlier array with more shards is not taken in.
#SBATCH --job-name=rolab-merge
#SBATCH --output=slurm-%j.out
set -euo pipefail

if [ $# -lt 1 ] || ! [[ $1 =~ ^[1-9][0-9]*$ ]]; then
  echo "usage: $0 N [OUT] [rolab merge options...]   (N: the number of shards)" >&2
  exit 2
fi
shards=$1
out=${2:-studies}
shift $(($# >= 2 ? 2 : 1))
dirs=()
for ((k = 1; k <= shards; ++k)); do dirs+=("$out/s$k"); done
cmd=("${ROLAB:-build/bin/rolab}" merge "${dirs[@]}" --out "$out/all" "$@")
echo "merge.sh: ${cmd[*]}" >&2
exec "${cmd[@]}"
