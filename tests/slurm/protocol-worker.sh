#!/bin/bash
# A tiny worker for the Slurm executor's tests: speaks the worker protocol (docs/worker-protocol.md)
# on stdout without LAMMPS.
#   protocol-worker.sh JOB_ID ok                 hello, progress, result; exit 0
#   protocol-worker.sh JOB_ID fail               hello, error; exit 1
#   protocol-worker.sh JOB_ID sleep SECONDS      hello, a progress event per second; on SIGTERM a
#                                                checkpoint event (file "restart.ckpt" in the cwd)
#                                                and exit 75; after SECONDS a result, exit 0
set -u
job_id=$1 mode=$2
hello() {
  printf '{"v":1,"event":"hello","protocol":1,"worker":"protocol-worker.sh","lammps_version":"none","job_id":"%s","host":"%s","resumed":%s}\n' \
    "$job_id" "$(hostname)" "$([[ -f restart.ckpt ]] && echo true || echo false)"
}
progress() { printf '{"v":1,"event":"progress","step":%d,"strain":0.0,"phi":0.5,"I":0.01,"mu":0.3,"Z":4.0}\n' "$1"; }
result() {
  printf '{"v":1,"event":"result","status":"steady","steps":%d,"converged":true,"stats":{},"series_file":"series.csv"}\n' "$1"
}
checkpoint() {
  echo "step $step" > restart.ckpt
  printf '{"v":1,"event":"checkpoint","step":%d,"file":"restart.ckpt"}\n' "$step"
  exit 75
}
hello
case $mode in
  ok) progress 100; result 100; exit 0 ;;
  fail) printf '{"v":1,"event":"error","message":"requested failure","kind":"test"}\n'; exit 1 ;;
  sleep)
    step=0
    trap checkpoint TERM
    for ((t = 0; t < $3; ++t)); do
      step=$((step + 100)); progress "$step"
      sleep 1 & wait $!
    done
    result "$step"; exit 0 ;;
  *) echo "protocol-worker.sh: unknown mode $mode" >&2; exit 2 ;;
esac
