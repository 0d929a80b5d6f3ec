#!/usr/bin/env bash
# Slurm for real: a one-node cluster on localhost (Debian's slurm-wlm and munge), a small
# study submitted as the job array of its `slurm.sh` with sbatch, `sandbag study collect`,
# and its study.csv compared with the same study run directly. The three cases share one
# 4 mm bed and two tasks run at once, so the bed cache's lock is exercised across jobs.
#
#   tests/slurm_one_node.sh [path/to/sandbag]     (as root; installs Slurm if missing)
#
# Any step that fails (no Slurm, a daemon that does not start, a job that fails) ends the
# script with a non-zero status and the reason: it never passes without the cluster.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
EXE="$(realpath "${1:-$ROOT/target/release/sandbag}")"
[ -x "$EXE" ] || { echo "FAIL: no sandbag binary at $EXE (cargo build --release)"; exit 1; }
fail() { echo "FAIL: $*"; for f in "$W"/slurmctld.log "$W"/slurmd.log; do [ -f "$f" ] && { echo "--- $f"; tail -20 "$f"; }; done; exit 1; }

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  [ "$(id -u)" = 0 ] || { echo "FAIL: Slurm is not installed and this is not root"; exit 1; }
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -q >/dev/null && apt-get install -y -q slurm-wlm munge >/dev/null \
    || { echo "FAIL: apt-get install slurm-wlm munge"; exit 1; }
fi
[ "$(id -u)" = 0 ] || { echo "FAIL: the test cluster's daemons run as root"; exit 1; }

W="$(mktemp -d /tmp/sandbag-slurm.XXXXXX)"
chmod 755 "$W"
cleanup() {
  [ -f "$W/slurmd.pid" ] && kill "$(cat "$W/slurmd.pid")" 2>/dev/null || true
  [ -f "$W/slurmctld.pid" ] && kill "$(cat "$W/slurmctld.pid")" 2>/dev/null || true
  [ -f "$W/munged.pid" ] && kill "$(cat "$W/munged.pid")" 2>/dev/null || true
  # The folder is kept when the test failed, for its logs.
  [ "${rm_on_pass:-0}" = 1 ] && { sleep 1; rm -rf "$W"; }
  true
}
trap cleanup EXIT

# munge: a key of this cluster's own, the daemon on a socket of its own.
mkdir -p "$W/munge"
chown munge:munge "$W/munge"
dd if=/dev/urandom of="$W/munge/munge.key" bs=1 count=1024 status=none
chown munge:munge "$W/munge/munge.key"
chmod 400 "$W/munge/munge.key"
SOCK="$W/munge/munge.socket"
runuser -u munge -- /usr/sbin/munged --key-file="$W/munge/munge.key" --socket="$SOCK" \
  --pid-file="$W/munge/munged.pid" --log-file="$W/munge/munged.log" --seed-file="$W/munge/seed" \
  || fail "munged did not start"
cp "$W/munge/munged.pid" "$W/munged.pid"
munge -n -S "$SOCK" | unmunge -S "$SOCK" >/dev/null || fail "munge cannot encode and decode a credential"

HOST="$(hostname -s)"
mkdir -p "$W/state" "$W/spool"
cat > "$W/slurm.conf" <<CONF
ClusterName=sandbag-test
SlurmctldHost=$HOST(127.0.0.1)
AuthType=auth/munge
AuthInfo=socket=$SOCK
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
SlurmctldPort=16817
SlurmdPort=16818
StateSaveLocation=$W/state
SlurmdSpoolDir=$W/spool
SlurmctldPidFile=$W/slurmctld.pid
SlurmdPidFile=$W/slurmd.pid
SlurmctldLogFile=$W/slurmctld.log
SlurmdLogFile=$W/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
ReturnToService=2
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
MinJobAge=3600
# Four CPUs declared on a machine that may have two: two 2-CPU tasks at once.
SlurmdParameters=config_overrides
NodeName=$HOST NodeAddr=127.0.0.1 CPUs=4 RealMemory=2000 State=UNKNOWN
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$W/slurm.conf"
/usr/sbin/slurmctld -i || fail "slurmctld did not start"
/usr/sbin/slurmd || fail "slurmd did not start"
for _ in $(seq 60); do
  state="$(sinfo -h -N -o '%T' 2>/dev/null | head -1)"
  [ "$state" = idle ] && break
  sleep 1
done
[ "$state" = idle ] || fail "the node is '${state:-not known}', not idle, after 60 s"
echo "cluster up: $(sinfo -h -N -o '%N %T %c CPUs')"

# The study: three projectile speeds on one 4 mm bed.
mkdir -p "$W/study"
cat > "$W/study/speeds.toml" <<TOML
name = "slurm-speeds"
base = "paper"
realisations = 1
[set]
"bed.thickness" = 0.004
[sweep]
"projectile.speed" = [4.0, 5.0, 6.0]
TOML
chmod -R a+rwX "$W/study"
export SANDBAG_CACHE="$W/cache"   # shared by the array's tasks, as on a cluster's file system
"$EXE" study "$W/study/speeds.toml" --emit-slurm "$W/array" || fail "--emit-slurm"
JOB="$(sbatch --parsable --export=ALL "$W/array/slurm.sh")" || fail "sbatch refused slurm.sh"
echo "submitted job array $JOB"
for _ in $(seq 900); do
  left="$(squeue -h -j "$JOB" 2>/dev/null | wc -l)"
  [ "$left" = 0 ] && break
  sleep 1
done
[ "$left" = 0 ] || fail "job $JOB still queued or running after 900 s"
scontrol -o show job "$JOB" \
  | sed -E 's/.*(JobId=[0-9]+).*(ArrayJobId=[0-9]+).*(ArrayTaskId=[0-9]+).*(JobState=[A-Z_]+).*/\1 \2 \3 \4/' \
  | tee "$W/states.txt"
n_done="$(grep -c 'JobState=COMPLETED' "$W/states.txt" || true)"
[ "$n_done" = 3 ] || { cat "$W"/array/slurm-*.out; fail "$n_done of 3 array tasks COMPLETED"; }
for f in "$W"/array/slurm-*.out; do echo "--- $(basename "$f")"; cat "$f"; done

"$EXE" study collect "$W/array" || fail "sandbag study collect"
preparing="$(cat "$W"/array/slurm-*.out | grep -c '^bed: preparing' || true)"
echo "bed preparations across the array: $preparing; tasks that waited for another's: $(cat "$W"/array/slurm-*.out | grep -c "waiting for pid" || true)"
[ "$preparing" -le 1 ] || fail "the tasks prepared the shared bed $preparing times"

SANDBAG_CACHE="$W/cache-direct" "$EXE" study "$W/study/speeds.toml" --out "$W/direct" --quiet >/dev/null \
  || fail "the direct run of the study"
cmp "$W/array/study.csv" "$W/direct/study.csv" || fail "study.csv of the array differs from the direct run's"
rm_on_pass=1
echo "PASS: job array $JOB, 3 tasks COMPLETED; study.csv equals the direct run's ($(wc -l < "$W/direct/study.csv") lines)"
