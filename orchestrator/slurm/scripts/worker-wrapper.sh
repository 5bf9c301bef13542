#!/bin/bash
#% Template of slurm-job.sh, written into each job directory (batch_scripts.cpp renders it;
#% lines starting with "#%" are dropped). It runs the worker command and leaves the files the
#% executor watches: {{STARTED_FILE}} ("<slurm id> <host> <pid> <epoch>"), {{STDOUT_FILE}},
#% {{STDERR_FILE}}, {{SIGNAL_FILE}} (SIGTERM received) and {{EXIT_CODE_FILE}}.
#% Placeholders: JOB_ID, JOB_DIR (quoted), COMMAND (quoted words), the file names.
# rheosweep: runs the worker of job {{JOB_ID}} under Slurm and
# records its start, stdout, SIGTERM and exit status in this directory.
cd {{JOB_DIR}} || exit 97
if [[ -n ${SLURM_ARRAY_JOB_ID:-} ]]; then id=${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}; else id=${SLURM_JOB_ID:-none}; fi
term=0
worker=
trap 'term=1; printf "TERM %s\n" "$(date +%s)" > {{SIGNAL_FILE}}; [[ -n $worker ]] && kill -TERM "$worker" 2>/dev/null' TERM
{{COMMAND}} > {{STDOUT_FILE}} 2> {{STDERR_FILE}} &
worker=$!
if [[ -n ${RHEO_SLURM_WATCH_CANCEL:-} ]]; then  # packed allocation: {{CANCEL_FILE}} stops this worker
  ( while kill -0 "$worker" 2>/dev/null; do
      if [[ -s {{CANCEL_FILE}} ]]; then sig=$(<{{CANCEL_FILE}}); rm -f {{CANCEL_FILE}}; kill -"$sig" "$worker" 2>/dev/null; fi
      sleep 1
    done ) &
fi
printf '%s %s %s %s\n' "$id" "$(hostname)" "$worker" "$(date +%s)" > {{STARTED_FILE}}.tmp && mv -f {{STARTED_FILE}}.tmp {{STARTED_FILE}}
wait "$worker"; rc=$?
# A trap interrupts wait (status > 128): wait again for the worker's own status.
while (( term == 1 && rc > 128 )); do term=2; wait "$worker"; s=$?; (( s == 127 )) && break; rc=$s; done
printf '%s\n' "$rc" > {{EXIT_CODE_FILE}}.tmp && mv -f {{EXIT_CODE_FILE}}.tmp {{EXIT_CODE_FILE}}
exit "$rc"
