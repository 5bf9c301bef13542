#!/usr/bin/env bash
# Stops the Slurm daemons that scripts/slurm-up.sh started (slurmd, slurmctld, munged), and
# only those: each pid recorded in $RHEO_SLURM_STATE_DIR (default /run/rheo-slurm) is signalled
# only if that process is still the daemon it was. Daemons started by anyone else are left alone.
set -euo pipefail

state_dir=${RHEO_SLURM_STATE_DIR:-/run/rheo-slurm}
log() { echo "slurm-down: $*" >&2; }

stop_recorded() {
  local name=$1 file="$state_dir/$1.pid" pid
  [[ -s $file ]] || return 0
  pid=$(cat "$file")
  if [[ -r /proc/$pid/comm && $(cat "/proc/$pid/comm") == "$name" ]]; then
    log "stopping $name (pid $pid)"
    kill -TERM "$pid"
    for _ in $(seq 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    if kill -0 "$pid" 2>/dev/null; then
      log "$name (pid $pid) still running after 10 s; sending SIGKILL"
      kill -KILL "$pid"
    fi
  else
    log "$name pid $pid is no longer $name; nothing to stop"
  fi
  rm -f "$file"
}

if [[ ! -d $state_dir ]]; then
  log "nothing recorded in $state_dir: no daemons of ours to stop"
  exit 0
fi
stop_recorded slurmd
stop_recorded slurmctld
stop_recorded munged
rmdir "$state_dir" 2>/dev/null || true
