#!/usr/bin/env bash
# A study as a real Slurm job array: starts a one-node Slurm cluster on this machine (munged,
# slurmctld, slurmd from Debian's munge and slurm-wlm, as root, everything in a scratch folder with
# its own ports and munge socket, so it can run beside other tests and other clusters), submits the
# study with tools/slurm/study_array.sh as two arrays (shards 1-2 with --cpus-per-task, 3-4 without),
# merges them with tools/slurm/merge.sh as a job that depends on both, runs the same study locally
# without shards and compares the summaries byte for byte. The daemons are stopped on every exit.
#
#   bash tests/tools/test_slurm.sh ROLAB_BINARY SOURCE_DIR
#
# Fails (does not skip) when not root or when a package is missing: CI runs as root and
# tools/dev.sh installs slurm-wlm and munge.
set -euo pipefail

rolab=$(realpath "${1:?usage: test_slurm.sh ROLAB_BINARY SOURCE_DIR}")
src=$(realpath "${2:?usage: test_slurm.sh ROLAB_BINARY SOURCE_DIR}")
shards=4
started=$EPOCHREALTIME

fail() {
  echo "test_slurm: FAILED: $*" >&2
  exit 1
}
log() { echo "test_slurm: $(awk -v a="$started" -v b="$EPOCHREALTIME" 'BEGIN { printf "%5.1f", b - a }') s: $*" >&2; }

[ "$(id -u)" -eq 0 ] || fail "this test needs root (it starts munged, slurmctld and slurmd; CI runs as root)"
command -v runuser >/dev/null || fail "runuser not found (Debian package util-linux)"
for c in munged munge unmunge slurmctld slurmd sbatch sinfo squeue scancel python3; do
  command -v "$c" >/dev/null ||
    fail "'$c' not found: install the Debian packages slurm-wlm and munge (bash tools/dev.sh installs them)"
done
id munge >/dev/null 2>&1 || fail "no 'munge' user: install the Debian package munge"
[ -x "$rolab" ] || fail "$rolab is not an executable"

scratch=$(mktemp -d "${TMPDIR:-/tmp}/rolab-slurm.XXXXXX")
chmod 755 "$scratch"  # munged (as munge) must reach its socket under it

# Daemons by pid file: TERM, wait (a zombie counts as gone: nobody may reap it here), then KILL.
alive() { [ -e "/proc/$1" ] && [ "$(awk '{print $3}' "/proc/$1/stat" 2>/dev/null)" != Z ]; }
stop() {
  local name=$1 pidfile=$2 pid
  [ -s "$pidfile" ] || return 0
  pid=$(cat "$pidfile")
  [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = "$name" ] || return 0
  kill -TERM "$pid" 2>/dev/null || true
  for _ in $(seq 50); do alive "$pid" || return 0; sleep 0.1; done
  echo "test_slurm: $name ($pid) did not stop in 5 s; killing it" >&2
  kill -KILL "$pid" 2>/dev/null || true
}
cleanup() {
  local status=$?
  trap - EXIT INT TERM
  # Jobs first (a timeout may leave some): their steps would outlive slurmd.
  if [ -n "${SLURM_CONF:-}" ] && [ -s "$scratch/slurmctld.pid" ] && alive "$(cat "$scratch/slurmctld.pid")"; then
    scancel --quiet --user=root 2>/dev/null || true
    for _ in $(seq 100); do [ -z "$(squeue -h -o %A 2>/dev/null)" ] && break; sleep 0.1; done
  fi
  stop slurmd "$scratch/slurmd.pid"
  stop slurmctld "$scratch/slurmctld.pid"
  stop munged "$scratch/munge/munged.pid"
  if [ "$status" -ne 0 ]; then
    for f in "$scratch"/log/*.log "$scratch"/work/slurm-*.out; do
      [ -f "$f" ] || continue
      echo "---- $f (last 30 lines)" >&2
      tail -n 30 "$f" >&2
    done
  fi
  if [ "${ROLAB_KEEP_SCRATCH:-0}" = 1 ]; then echo "test_slurm: kept $scratch" >&2; else rm -rf "$scratch"; fi
  exit "$status"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# ---- munge: its own key and socket, so it neither needs nor disturbs a munged of the machine.
mkdir -p "$scratch/munge/private"
head -c 1024 /dev/urandom >"$scratch/munge/private/munge.key"
chown -R munge:munge "$scratch/munge"
chmod 755 "$scratch/munge"
chmod 700 "$scratch/munge/private"
chmod 400 "$scratch/munge/private/munge.key"
socket=$scratch/munge/munge.socket
runuser -u munge -- munged --socket="$socket" --key-file="$scratch/munge/private/munge.key" \
  --pid-file="$scratch/munge/munged.pid" --log-file="$scratch/munge/private/munged.log" \
  --seed-file="$scratch/munge/private/munged.seed" || fail "munged did not start: $(cat "$scratch/munge/private/munged.log")"
munge -S "$socket" -n | unmunge -S "$socket" | grep -q 'STATUS: *Success' || fail "munge -n | unmunge does not succeed"
log "munged up"

# ---- slurm.conf (facts in the project's Slurm notes: no cgroups, no accounting, root, a scratch folder).
read -r ctld_port slurmd_port < <(python3 -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(*[x.getsockname()[1] for x in s])')
host=$(hostname -s)
cpus=$(nproc)
cpt=$((cpus >= 2 ? 2 : 1))
mkdir -p "$scratch/state" "$scratch/spool" "$scratch/log" "$scratch/work"
conf=$scratch/slurm.conf
cat >"$conf" <<EOF
ClusterName=rolab$$
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket
StateSaveLocation=$scratch/state
SlurmdSpoolDir=$scratch/spool
SlurmctldPidFile=$scratch/slurmctld.pid
SlurmdPidFile=$scratch/slurmd.pid
SlurmctldLogFile=$scratch/log/slurmctld.log
SlurmdLogFile=$scratch/log/slurmd.log
MailProg=/bin/true
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
ReturnToService=2
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=256 State=UNKNOWN
PartitionName=rolab Nodes=$host Default=YES MaxTime=10 State=UP
EOF
export SLURM_CONF=$conf
unset SLURM_JOB_ID SLURM_ARRAY_JOB_ID SBATCH_PARTITION SBATCH_ACCOUNT  # nothing from an outer allocation

slurmctld -f "$conf" >"$scratch/log/slurmctld.out" 2>&1 || fail "slurmctld did not start"
slurmd -f "$conf" >"$scratch/log/slurmd.out" 2>&1 || fail "slurmd did not start"
deadline=$(($(date +%s) + 30))
until [ "$(sinfo -h -N -o %T 2>/dev/null)" = idle ]; do
  [ "$(date +%s)" -lt "$deadline" ] || fail "the node is not idle after 30 s (sinfo: $(sinfo -N 2>&1 | tr '\n' ' '))"
  sleep 0.5
done
log "node $host idle ($cpus CPUs, slurmctld port $ctld_port, slurmd port $slurmd_port)"

# ---- the study: 8 runs of two variations of the short test scenario, in a working folder.
work=$scratch/work
cd "$work"
cat >study.yaml <<EOF
version: 1
name: slurm_short
scenario: $src/tests/tools/short.yaml
runs: 8
seed: 19
divergence_threshold_m: 1.0
burn_in_s: 2
variations:
  - {name: nominal, set: []}
  - {name: noisy, set: [sensors.uwb.sigma_m=0.2, range.sigma_m=0.2]}
EOF
export ROLAB=$rolab  # the jobs inherit the environment; the scripts' default is build/bin/rolab

# Shards 1-2 ask for CPUs (--jobs SLURM_CPUS_PER_TASK), 3-4 do not (--jobs 1). The first array's
# highest task id is 2, so it is told N; the second one's is N.
a1=$(ROLAB_SHARDS=$shards sbatch --parsable --array=1-2 --cpus-per-task="$cpt" --time=5 \
  "$src/tools/slurm/study_array.sh" study.yaml) || fail "sbatch of shards 1-2 failed"
a2=$(sbatch --parsable --array=3-$shards --time=5 "$src/tools/slurm/study_array.sh" study.yaml) ||
  fail "sbatch of shards 3-$shards failed"
# The merge as a job after both arrays (cancelled when a shard fails: --kill-on-invalid-dep).
m=$(sbatch --parsable --dependency="afterok:$a1:$a2" --kill-on-invalid-dep=yes --time=5 \
  "$src/tools/slurm/merge.sh" "$shards" studies --no-plots) || fail "sbatch of the merge failed"
log "submitted arrays $a1 (--cpus-per-task=$cpt) and $a2, merge $m"

# Meanwhile, the same study locally and unsharded.
timeout 120 "$rolab" study study.yaml --out local --jobs 1 --no-plots --quiet >/dev/null || fail "the local study failed"
log "local study done"

# Until the merge job has ended. Polled here rather than with sbatch --wait, which sleeps 2, 4, 8, 16,
# 32 s between its looks and made the test half a minute longer. Finished jobs stay in scontrol's
# view for MinJobAge (300 s), no accounting needed.
states() { scontrol -o show job "$1" | grep -o 'JobState=[A-Z_]*' | cut -d= -f2 | sort -u | tr '\n' ' '; }
deadline=$(($(date +%s) + 120))
while states "$m" | grep -Eq 'PENDING|CONFIGURING|RUNNING|COMPLETING|SUSPENDED'; do
  [ "$(date +%s)" -lt "$deadline" ] || fail "the jobs did not end within 120 s (merge: $(states "$m"))"
  sleep 0.3
done
for j in "$a1" "$a2" "$m"; do
  [ "$(states "$j")" = "COMPLETED " ] || fail "job $j ended $(states "$j")(not COMPLETED)"
done
log "arrays and merge done"

for k in $(seq "$shards"); do
  [ -f "studies/s$k/study.json" ] || fail "studies/s$k holds no shard"
done
for k in 1 2; do
  grep -q -- "--shard $k/$shards --jobs $cpt " "slurm-${a1}_$k.out" || fail "shard $k did not run with --jobs $cpt"
done
for k in $(seq 3 "$shards"); do
  grep -q -- "--shard $k/$shards --jobs 1 " "slurm-${a2}_$k.out" || fail "shard $k did not run with --jobs 1"
done
same=0
for f in summary.json summary.csv summary.md anees.csv; do
  [ -f "local/$f" ] || fail "local/$f is missing"
  [ -f "studies/all/$f" ] || fail "studies/all/$f is missing"
  if ! cmp -s "local/$f" "studies/all/$f"; then
    diff "local/$f" "studies/all/$f" | head -n 20 >&2
    fail "studies/all/$f differs from the local study's"
  fi
  same=$((same + 1))
done
grep -q '"finished": 8' studies/all/summary.json || fail "the merged summary does not count 8 finished runs"
log "PASSED: $same summary files of the merged array equal the local study's"
