#!/usr/bin/env bash
# A one-node SLURM cluster on this machine for tests/slurm.rs: this host is the controller and the
# only node. Everything (config, munge key and socket, state, logs, pids) lives in DIR, so nothing
# system-wide is touched and several test runs cannot collide (the ports come from the caller).
#   cluster.sh start DIR PORT    write DIR/slurm.conf, start munged, slurmctld, slurmd; wait for the node
#   cluster.sh stop DIR          stop the daemons this script started, by the pids it recorded
# Needs root (slurmd runs the jobs as their submitter) and Debian's slurm-wlm and munge.
set -euo pipefail
cmd=$1
dir=$(realpath -m "$2")

fail() { echo "slurm test cluster: $*" >&2; exit 1; }

stop() {
  for name in slurmd slurmctld munged; do
    if [ -s "$dir/$name.pid" ]; then
      pid=$(cat "$dir/$name.pid")
      kill "$pid" 2>/dev/null || true
      for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
      kill -9 "$pid" 2>/dev/null || true
      rm -f "$dir/$name.pid"
    fi
  done
}

case $cmd in
stop) stop; exit 0 ;;
start) ;;
*) fail "usage: cluster.sh start DIR PORT | stop DIR" ;;
esac

port=$3
[ "$(id -u)" = 0 ] || fail "needs root (slurmd runs the jobs as their submitter)"
for exe in munged slurmctld slurmd sbatch sinfo; do
  command -v "$exe" >/dev/null || [ -x "/usr/sbin/$exe" ] || fail "$exe not found: apt-get install slurm-wlm munge"
done
export PATH=$PATH:/usr/sbin
mkdir -p "$dir/state" "$dir/spool" "$dir/munge"
chmod 700 "$dir/munge"
host=$(hostname -s)
cpus=$(nproc)

# munge: our own key (created if absent), socket and daemon.
[ -s "$dir/munge/munge.key" ] || mungekey --create --keyfile="$dir/munge/munge.key" >/dev/null 2>&1 \
  || dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
chmod 600 "$dir/munge/munge.key"
munged --force --socket="$dir/munge/munge.socket" --key-file="$dir/munge/munge.key" \
  --pid-file="$dir/munged.pid" --log-file="$dir/munged.log" --seed-file="$dir/munge/munge.seed" \
  || fail "munged did not start: $(tail -n 3 "$dir/munged.log" 2>/dev/null)"

cat > "$dir/slurm.conf" <<CONF
ClusterName=tendontest
SlurmctldHost=$host
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$dir/munge/munge.socket
CredType=cred/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MaxArraySize=1001
NodeName=$host CPUs=$cpus State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$dir/slurm.conf

slurmctld -c -f "$dir/slurm.conf" || fail "slurmctld did not start: $(tail -n 3 "$dir/slurmctld.log" 2>/dev/null)"
slurmd -f "$dir/slurm.conf" || fail "slurmd did not start: $(tail -n 3 "$dir/slurmd.log" 2>/dev/null)"
# The daemons write their pid files once they are up; wait for the node to be idle.
for _ in $(seq 100); do
  state=$(sinfo -h -N -o %t 2>/dev/null | head -n 1 || true)
  [ "$state" = idle ] && exit 0
  sleep 0.2
done
fail "the node did not become idle (state '${state:-none}'); slurmctld: $(tail -n 2 "$dir/slurmctld.log" 2>/dev/null); slurmd: $(tail -n 2 "$dir/slurmd.log" 2>/dev/null)"
