#!/bin/bash
#% Template of a packed allocation (pack_mode "allocation"): SLOTS lanes; lane k runs jobs
#% k, k + SLOTS, ... of MANIFEST in turn. A job is claimed (mkdir CLAIM_DIR) before it starts,
#% so the orchestrator can withdraw one that has not; SIGTERM to the batch shell stops new
#% starts and is passed to the running wrappers (their workers checkpoint).
{{SBATCH_OPTIONS}}mapfile -t dirs < {{MANIFEST}}
slots={{SLOTS}}
run_lane() {
  local lane=$1 i stop=0 wrapper=
  trap 'stop=1; [[ -n $wrapper ]] && kill -TERM "$wrapper" 2>/dev/null' TERM
  for ((i = lane; i < ${#dirs[@]}; i += slots)); do
    ((stop)) && break
    mkdir "${dirs[i]}/{{CLAIM_DIR}}" 2>/dev/null || continue
    RHEO_SLURM_WATCH_CANCEL=1 /bin/bash "${dirs[i]}/{{WRAPPER_FILE}}" &
    wrapper=$!
    wait "$wrapper"; while kill -0 "$wrapper" 2>/dev/null; do wait "$wrapper"; done
    wrapper=
  done
}
lanes=()
trap 'for p in "${lanes[@]}"; do kill -TERM "$p" 2>/dev/null; done' TERM
for ((lane = 0; lane < slots; ++lane)); do run_lane "$lane" & lanes+=($!); done
wait; while [[ -n $(jobs -rp) ]]; do wait; done
exit 0
