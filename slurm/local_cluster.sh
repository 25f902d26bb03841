#!/usr/bin/env bash
# A one-machine Slurm cluster in a folder of its own, for trying the job-array campaigns
# (docs/cluster.md) without a cluster: a private munged (own key and socket), slurmctld and
# slurmd with one partition, `campaign`, of this machine's CPUs. Touches nothing of a Slurm or
# munge set up on the machine (no /etc/slurm, no /run/munge): every path is under DIR.
#
#   slurm/local_cluster.sh start DIR   # then: export SLURM_CONF=DIR/slurm.conf
#   slurm/local_cluster.sh stop DIR
#
# Needs root (slurmd starts the jobs as their users) and the packages of slurm_packages.txt
# (./catkin_ws_setup.sh --with-slurm). The ports (controller 6917, node 6918) are fixed:
# one such cluster per machine.
set -euo pipefail
export PATH="/usr/bin:/bin:/usr/sbin:/sbin:$PATH"

die() { echo "local_cluster.sh: error: $*" >&2; exit 2; }
[ $# -eq 2 ] || die "usage: $0 start|stop DIR"
ACTION="$1"
mkdir -p "$2"
DIR="$(cd "$2" && pwd)"
CONTROLLER_PORT=6917
NODE_PORT=6918

stop_daemon() {  # stop_daemon PIDFILE NAME: SIGTERM, then SIGKILL after 10 s
  local pid
  [ -f "$1" ] || return 0
  pid="$(cat "$1")"
  if kill "$pid" 2>/dev/null; then
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.2; done
    kill -9 "$pid" 2>/dev/null && echo "local_cluster.sh: $2 did not stop: killed" >&2
  fi
  rm -f "$1"
}

if [ "$ACTION" = stop ]; then
  stop_daemon "$DIR/slurmd.pid" slurmd
  stop_daemon "$DIR/slurmctld.pid" slurmctld
  stop_daemon "$DIR/munged.pid" munged
  echo "local_cluster.sh: stopped the cluster of $DIR"
  exit 0
fi
[ "$ACTION" = start ] || die "unknown action '$ACTION' (start or stop)"
[ "$(id -u)" -eq 0 ] || die "needs root: slurmd runs each job as its user"
for program in munged mungekey slurmctld slurmd sbatch sinfo; do
  command -v "$program" >/dev/null || die "$program is missing: install Slurm with ./catkin_ws_setup.sh --with-slurm"
done
for port in "$CONTROLLER_PORT" "$NODE_PORT"; do
  if timeout 2 bash -c 'exec 3<>"/dev/tcp/127.0.0.1/$1"' _ "$port" 2>/dev/null; then
    die "port $port is in use (another local cluster? $0 stop ITS_DIR)"
  fi
done

mkdir -p "$DIR/state" "$DIR/spool"
[ -f "$DIR/munge.key" ] || mungekey --create --keyfile="$DIR/munge.key"
chmod 600 "$DIR/munge.key"
# The node as slurmd sees it (CPUs, sockets, memory), and this machine's name.
node="$(slurmd -C | head -1)"
host="$(hostname -s)"
cat > "$DIR/slurm.conf" <<EOF
# Written by slurm/local_cluster.sh: a one-machine cluster whose files are all in $DIR.
ClusterName=pruning-local
SlurmctldHost=$host
SlurmctldPort=$CONTROLLER_PORT
SlurmdPort=$NODE_PORT
SlurmUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$DIR/munge.socket
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/slurmctld.pid
SlurmdPidFile=$DIR/slurmd.pid
SlurmctldLogFile=$DIR/slurmctld.log
SlurmdLogFile=$DIR/slurmd.log
# No cgroups (containers often have none to give): processes tracked through /proc.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
$node State=UNKNOWN
PartitionName=campaign Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF

munged --force --socket="$DIR/munge.socket" --key-file="$DIR/munge.key" \
  --pid-file="$DIR/munged.pid" --log-file="$DIR/munged.log" --seed-file="$DIR/munged.seed"
export SLURM_CONF="$DIR/slurm.conf"
slurmctld -i
slurmd
for _ in $(seq 60); do
  state="$(sinfo -h -n "$host" -o %T 2>/dev/null || true)"
  if [ "$state" = idle ]; then
    echo "local_cluster.sh: cluster up ($host: ${node#* }); use it with: export SLURM_CONF=$DIR/slurm.conf"
    exit 0
  fi
  sleep 0.5
done
die "the node did not come up (state '${state:-none}'): see $DIR/slurmctld.log and $DIR/slurmd.log"
