#!/usr/bin/env bash
# Starts a one-node Slurm on this host for rheosweep's tests (as root): installs slurm-wlm and
# munge if missing, creates the munge key, starts munged, writes /etc/slurm/slurm.conf for this
# node, starts slurmctld then slurmd and waits until the node is idle.
#
# Idempotent: if a working Slurm answers already (sinfo lists a usable node), it is reused and
# nothing is started. Only the daemons this script started are recorded (their pids, in
# $RHEO_SLURM_STATE_DIR, default /run/rheo-slurm), and scripts/slurm-down.sh stops only those.
#
# Exit status: 0 Slurm is up; 1 it could not be started (the reason is on stderr); 3 not root
# and no Slurm is running (nothing to do without root).
set -euo pipefail

state_dir=${RHEO_SLURM_STATE_DIR:-/run/rheo-slurm}
conf=/etc/slurm/slurm.conf
conf_marker="# written by rheosweep scripts/slurm-up.sh"
log() { echo "slurm-up: $*" >&2; }

slurm_works() {
  # A node in a state that can run jobs (idle, mixed, allocated, completing).
  command -v sinfo >/dev/null 2>&1 || return 1
  local states
  states=$(timeout 10 sinfo -h -o '%T' 2>/dev/null) || return 1
  grep -Eq '^(idle|mixed|allocated|completing)' <<<"$states"
}

if slurm_works; then
  log "Slurm is already up ($(sinfo -h -o '%P %N %T' | head -1)); reusing it"
  exit 0
fi

if [[ $(id -u) -ne 0 ]]; then
  log "no working Slurm here and not root: cannot start one"
  exit 3
fi

mkdir -p "$state_dir"

# --- packages ------------------------------------------------------------------------------
if ! command -v slurmctld >/dev/null 2>&1 || ! command -v munged >/dev/null 2>&1; then
  log "installing slurm-wlm and munge (apt-get)"
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y -qq slurm-wlm munge >&2 || { apt-get update -qq && apt-get install -y -qq slurm-wlm munge >&2; }
fi

# --- munge ---------------------------------------------------------------------------------
if [[ ! -s /etc/munge/munge.key ]]; then
  log "creating /etc/munge/munge.key"
  install -d -o munge -g munge -m 0700 /etc/munge
  dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
fi
chown munge:munge /etc/munge/munge.key
chmod 0400 /etc/munge/munge.key
install -d -o munge -g munge -m 0755 /run/munge
install -d -o munge -g munge -m 0700 /var/lib/munge /var/log/munge

if ! (munge -n | unmunge >/dev/null) 2>/dev/null; then
  log "starting munged"
  runuser -u munge -- /usr/sbin/munged
  for _ in $(seq 50); do [[ -s /run/munge/munged.pid ]] && break; sleep 0.1; done
  cat /run/munge/munged.pid >"$state_dir/munged.pid"
  if ! (munge -n | unmunge >/dev/null); then
    log "munged started but 'munge -n | unmunge' fails; see /var/log/munge/munged.log"
    exit 1
  fi
fi

# --- slurm.conf ----------------------------------------------------------------------------
host=$(hostname -s)
cpus=$(nproc)
mem_mib=$(($(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024))
real_mem=$((mem_mib * 9 / 10))
# MPI jobs: srun starts OpenMPI ranks through PMIx when Slurm has the plugin.
mpi_default=none
if compgen -G "/usr/lib/*/slurm-wlm/mpi_pmix*.so" >/dev/null; then mpi_default=pmix; fi
if [[ -f $conf ]] && ! grep -qF "$conf_marker" "$conf"; then
  log "keeping the existing $conf (not written by this script)"
else
  install -d /etc/slurm
  cat >"$conf" <<EOF
$conf_marker
ClusterName=rheo
SlurmctldHost=$host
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
MinJobAge=120
KillWait=10
JobCompType=jobcomp/filetxt
JobCompLoc=/var/log/slurm/jobcomp.log
MaxArraySize=4001
MpiDefault=$mpi_default
NodeName=$host CPUs=$cpus RealMemory=$real_mem State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
fi
install -d /var/spool/slurmctld /var/spool/slurmd /var/log/slurm

# --- daemons -------------------------------------------------------------------------------
pid_alive() { [[ -n ${1:-} ]] && kill -0 "$1" 2>/dev/null; }
pid_of_file() { [[ -s $1 ]] && cat "$1" || true; }

if ! pid_alive "$(pid_of_file /run/slurmctld.pid)"; then
  log "starting slurmctld"
  slurmctld
  for _ in $(seq 100); do pid_alive "$(pid_of_file /run/slurmctld.pid)" && break; sleep 0.1; done
  pid_of_file /run/slurmctld.pid >"$state_dir/slurmctld.pid"
fi
if ! pid_alive "$(pid_of_file /run/slurmd.pid)"; then
  log "starting slurmd"
  slurmd
  for _ in $(seq 100); do pid_alive "$(pid_of_file /run/slurmd.pid)" && break; sleep 0.1; done
  pid_of_file /run/slurmd.pid >"$state_dir/slurmd.pid"
fi

for _ in $(seq 60); do
  if slurm_works; then
    log "Slurm is up: $(sinfo -h -o '%P %N %T %c CPUs')"
    exit 0
  fi
  # A node left down/drained by an earlier unclean stop comes back on request.
  if sinfo -h -o '%T' 2>/dev/null | grep -Eq '^(down|drain)'; then
    scontrol update NodeName="$host" State=RESUME 2>/dev/null || true
  fi
  sleep 0.5
done
log "Slurm did not become usable within 30 s: $(sinfo 2>&1 | tail -2 | tr '\n' ' ')"
log "see /var/log/slurm/slurmctld.log and /var/log/slurm/slurmd.log"
exit 1
