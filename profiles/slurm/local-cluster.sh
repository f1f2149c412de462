#!/usr/bin/env bash
# Bring a one-node SLURM cluster up or down on localhost, as root, without systemd or cgroups
# (Debian's slurm-wlm and munge). Used by the SLURM test; not needed on a real cluster.
#   profiles/slurm/local-cluster.sh up DIR [--max-time MINUTES]
#       writes DIR/slurm.conf, starts munged, slurmctld, slurmd; --max-time sets the partition's
#       MaxTime (a site's wall-time limit per job; default none)
#   profiles/slurm/local-cluster.sh down DIR   # stops them
# After `up`, export SLURM_CONF=DIR/slurm.conf for sbatch/squeue/snakemake.
set -euo pipefail
cmd=${1:?up|down}
dir=$(realpath -m "${2:?state directory}")
max_time=INFINITE
if [ "${3:-}" = "--max-time" ]; then
  max_time=${4:?--max-time needs a number of minutes}
  case "$max_time" in
    ''|*[!0-9]*) echo "local-cluster: --max-time '$max_time': a whole number of minutes" >&2; exit 2 ;;
  esac
elif [ -n "${3:-}" ]; then
  echo "local-cluster: unknown option '$3' (allowed: --max-time MINUTES)" >&2
  exit 2
fi
mkdir -p "$dir"

down() {
  for pid in "$dir"/slurmd.pid "$dir"/slurmctld.pid "$dir"/munged.pid; do
    [ -f "$pid" ] && kill "$(cat "$pid")" 2>/dev/null || true
  done
  sleep 1
  for pid in "$dir"/slurmd.pid "$dir"/slurmctld.pid "$dir"/munged.pid; do
    [ -f "$pid" ] && kill -9 "$(cat "$pid")" 2>/dev/null || true
    rm -f "$pid"
  done
}

if [ "$cmd" = down ]; then
  down
  # the default config path, if it is our link (job steps look there: the executor drops SLURM_*)
  if [ -L /etc/slurm/slurm.conf ] && [ "$(readlink /etc/slurm/slurm.conf)" = "$dir/slurm.conf" ]; then
    rm -f /etc/slurm/slurm.conf
  fi
  exit 0
fi

for tool in munged slurmctld slurmd sbatch squeue; do
  command -v "$tool" >/dev/null || { echo "local-cluster: $tool not found (apt-get install slurm-wlm munge)" >&2; exit 1; }
done
cpus=$(nproc)
mem=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 * 3 / 4 ))
mkdir -p "$dir/state" "$dir/spool" "$dir/munge" /run/munge
if [ ! -s /etc/munge/munge.key ]; then
  mkdir -p /etc/munge
  dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
  chmod 400 /etc/munge/munge.key
fi
cat > "$dir/slurm.conf" <<CONF
ClusterName=local
SlurmctldHost=localhost(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
SlurmctldPort=16817
SlurmdPort=16818
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$dir/jobcomp.txt
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
MinJobAge=300
ReturnToService=2
MpiDefault=none
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
EnforcePartLimits=ALL
PartitionName=local Nodes=localhost Default=YES MaxTime=$max_time State=UP
CONF
export SLURM_CONF="$dir/slurm.conf"
# srun inside a job reads the default path: Snakemake's executor removes SLURM_* variables
mkdir -p /etc/slurm
if [ ! -e /etc/slurm/slurm.conf ] || [ -L /etc/slurm/slurm.conf ]; then
  ln -sfn "$dir/slurm.conf" /etc/slurm/slurm.conf
fi
munged --force --pid-file="$dir/munged.pid" --socket=/run/munge/munge.socket.2 \
  --log-file="$dir/munged.log" --seed-file="$dir/munge/seed" 2>>"$dir/munged.log"
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF" -N localhost
for _ in $(seq 60); do
  if sinfo -h -o %T 2>/dev/null | grep -qE '^(idle|mixed|allocated)'; then
    echo "local-cluster: up ($cpus CPUs, $mem MB, MaxTime $max_time); export SLURM_CONF=$SLURM_CONF"
    exit 0
  fi
  sleep 1
done
echo "local-cluster: node did not come up; see $dir/*.log" >&2
down
exit 1
