#!/usr/bin/env bash
# A real single-node Slurm on this machine (slurmctld + slurmd on localhost, munge, no systemd), for
# the sweep's cluster test. As root, with `slurm-wlm` and `munge` installed (.ci/run installs them):
#   scripts/slurm_local.sh start    # daemons up, the node idle; prints "slurm: up"
#   scripts/slurm_local.sh stop     # daemons stopped by their pid files
# The recipe is ../shared/CLUSTER.md's (verified on this machine kind).
set -euo pipefail
case "${1:-}" in
start)
  [ -s /etc/munge/munge.key ] || mungekey --create --force >/dev/null
  chown munge:munge /etc/munge/munge.key
  chmod 0400 /etc/munge/munge.key
  install -d -o munge -g munge -m 0755 /run/munge
  [ -e /run/munge/munged.pid ] && kill -0 "$(cat /run/munge/munged.pid)" 2>/dev/null \
    || su -s /bin/sh munge -c /usr/sbin/munged
  munge -n | unmunge >/dev/null
  H=$(hostname -s)
  CPUS=$(nproc)
  MEM=$(slurmd -C | sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p')
  mkdir -p /var/spool/slurmctld /var/spool/slurmd /var/log/slurm /etc/slurm
  cat > /etc/slurm/slurm.conf <<CONF
ClusterName=ci
SlurmctldHost=$H
SlurmUser=root
AuthType=auth/munge
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
NodeName=$H CPUs=$CPUS RealMemory=$MEM State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
  slurmctld
  slurmd
  for _ in $(seq 60); do
    if sinfo -h -o %t 2>/dev/null | grep -qx idle; then
      echo "slurm: up"
      exit 0
    fi
    sleep 1
  done
  echo "slurm: the node did not become idle in 60 s" >&2
  sinfo >&2 || true
  exit 1
  ;;
stop)
  for f in /run/slurmd.pid /run/slurmctld.pid /run/munge/munged.pid; do
    [ -e "$f" ] && kill "$(cat "$f")" 2>/dev/null || true
  done
  ;;
*)
  echo "usage: $0 start|stop" >&2
  exit 2
  ;;
esac
