#!/usr/bin/env bash
# A study on a real Slurm cluster of one machine: installs Debian's Slurm (slurmctld, slurmd,
# munge) if missing, starts it, runs a study of 200 cases as a job array of 8 tasks into one
# shared folder (`--shard $SLURM_ARRAY_TASK_ID/8`), waits, merges, and compares the tables byte
# for byte with the same study run unsharded. Needs root (it writes /etc/slurm and starts the
# daemons) and a release build (`cargo build --release`). Stops the daemons it started.
#
#   bash tools/slurm_check.sh [WORKDIR]        (default: target/slurm-check)
#
# docs/scenarios.md gives its output and time on this machine.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="$root/target/release/gaitlab"
work="$(realpath -m "${1:-$root/target/slurm-check}")"
[ -x "$bin" ] || { echo "slurm_check: build first: cargo build --release" >&2; exit 2; }
[ "$(id -u)" = 0 ] || { echo "slurm_check: run as root (it configures and starts Slurm)" >&2; exit 2; }

if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null; then
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q slurmctld slurmd slurm-client munge >/dev/null
fi
echo "slurm_check: $(slurmctld -V)"

host="$(hostname -s)"
cpus="$(nproc)"
rm -rf "$work"
mkdir -p "$work"/{spool,state,log}

# munge: a key of our own if there is none, and the daemon.
if [ ! -s /etc/munge/munge.key ]; then
  dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key 2>/dev/null
  chown munge:munge /etc/munge/munge.key && chmod 400 /etc/munge/munge.key
fi
mkdir -p /run/munge && chown munge:munge /run/munge
started_munge=0
if ! pgrep -x munged >/dev/null; then
  su -s /bin/sh munge -c "munged" && started_munge=1
fi

# One machine: controller and node. No cgroups (a container may not have them).
mkdir -p /etc/slurm
cat > /etc/slurm/slurm.conf <<CONF
ClusterName=gaitlab-check
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MpiDefault=none
NodeName=$host CPUs=$cpus State=UNKNOWN
PartitionName=check Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
stop() {
  scontrol shutdown >/dev/null 2>&1 || true
  sleep 1
  [ -f "$work/slurmd.pid" ] && kill "$(cat "$work/slurmd.pid")" 2>/dev/null || true
  [ -f "$work/slurmctld.pid" ] && kill "$(cat "$work/slurmctld.pid")" 2>/dev/null || true
  [ "$started_munge" = 1 ] && pkill -x munged || true
}
trap stop EXIT
slurmctld -c
slurmd -c
for _ in $(seq 1 60); do
  state="$(sinfo -h -n "$host" -o %T 2>/dev/null || true)"
  [ "$state" = idle ] && break
  sleep 1
done
[ "$state" = idle ] || { echo "slurm_check: node $host is '$state', not idle" >&2; cat "$work/log/slurmd.log" >&2; exit 1; }
echo "slurm_check: cluster up, node $host idle with $cpus CPUs"

# The study: 200 short walks (3 steps, 0.5 ms), a 10 x 20 grid of swing height and heel angle.
cat > "$work/study.toml" <<'TOML'
name = "slurm_check"
description = "200 three-step walks: H_ao x q_f"
[set.gait]
steps = 3
[set.sim]
settle = 0.3
effort_limit = "report"
[[axis]]
key = "gait.h_ao"
range = [0.14, 0.23, 0.01]
[[axis]]
key = "gait.q_f"
range = [0.0, 0.38, 0.02]
TOML

t0=$(date +%s.%N)
"$bin" sweep "$work/study.toml" -o "$work/unsharded" --jobs "$cpus" >"$work/unsharded.txt"
t1=$(date +%s.%N)

# The job array: 8 tasks, each one shard, all into one shared folder; the shard that finds the
# study complete writes the tables.
cat > "$work/job.sh" <<JOB
#!/bin/bash
#SBATCH --array=0-7
#SBATCH --cpus-per-task=1
#SBATCH --output=$work/log/task-%a.out
"$bin" sweep "$work/study.toml" -o "$work/shared" --shard \$SLURM_ARRAY_TASK_ID/8 --jobs 1
JOB
t2=$(date +%s.%N)
sbatch --wait --parsable "$work/job.sh" >"$work/jobid.txt"
t3=$(date +%s.%N)
# sbatch --wait exits non-zero when a task failed (set -e stops here then).
echo "slurm_check: job array $(cat "$work/jobid.txt"): all 8 tasks exited 0; the last line of each task:"
for a in $(seq 0 7); do tail -n 1 "$work/log/task-$a.out"; done

# The merge over the shared folder, then the comparisons, byte for byte.
"$bin" sweep merge "$work/shared" -o "$work/merged" >"$work/merge.txt"
cases=$(ls "$work/unsharded/cases" | wc -l)
status=0
for d in shared merged; do
  if diff -r "$work/unsharded" "$work/$d" >"$work/diff_$d.txt"; then
    echo "slurm_check: $d = unsharded, byte for byte ($(find "$work/$d" -type f | wc -l) files, $cases cases)"
  else
    echo "slurm_check: $d differs from unsharded: $work/diff_$d.txt" >&2
    status=1
  fi
done
printf 'slurm_check: unsharded %.1f s (%d threads), job array %.1f s (8 tasks on %d CPUs)\n' \
  "$(echo "$t1 - $t0" | bc)" "$cpus" "$(echo "$t3 - $t2" | bc)" "$cpus"
exit $status
