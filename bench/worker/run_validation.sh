#!/usr/bin/env bash
# Validation benchmark of rheosweep-worker (by hand; figures go to docs/validation.md).
# Runs N = 1000 at P = 1e-4 and 1e-3 across mu_ext, one job at a time, then fits mu(I), phi(I).
#   bench/worker/run_validation.sh WORKER OUTDIR [P...]
# Environment: MU_EXT (default "0.15 0.2 0.25 0.3 0.4 0.5"), N (1000), SEED (1),
#   MAX_STEPS_1e-3 / MAX_STEPS_1e-4 (300000 / 500000), MIN_STEPS (100000).
set -euo pipefail
worker=${1:?usage: run_validation.sh WORKER OUTDIR [P...]}
out=${2:?usage: run_validation.sh WORKER OUTDIR [P...]}
shift 2
pressures=("$@")
[[ ${#pressures[@]} -gt 0 ]] || pressures=(1e-3 1e-4)
mu_values=${MU_EXT:-"0.15 0.2 0.25 0.3 0.4 0.5"}
N=${N:-1000}
seed=${SEED:-1}
min_steps=${MIN_STEPS:-100000}
mkdir -p "$out"
for P in "${pressures[@]}"; do
  case $P in
    1e-3) max_steps=${MAX_STEPS_1e_3:-300000} ;;
    1e-4) max_steps=${MAX_STEPS_1e_4:-500000} ;;
    *) max_steps=${MAX_STEPS:-500000} ;;
  esac
  for mu in $mu_values; do
    dir="$out/N${N}_P${P}_mu${mu}_s${seed}"
    if [[ -f "$dir/result.json" ]]; then
      echo "skip $dir (done)"
      continue
    fi
    mkdir -p "$dir"
    cat > "$dir/JOB.json" <<JSON
{"schema": "rheosweep.job/1", "job_id": "validation-N${N}-P${P}-mu${mu}-s${seed}",
 "N": ${N}, "P": ${P}, "mu_ext": ${mu}, "seed": ${seed}, "job_dir": ".",
 "run": {"sample_interval": 100, "min_steps": ${min_steps}, "max_steps": ${max_steps},
         "checkpoint_interval": 100000, "progress_interval_s": 30}}
JSON
    resume=()
    [[ -f "$dir/checkpoint.json" ]] && resume=(--resume)
    echo "$(date +%T) run $dir"
    rc=0
    nice -n 5 "$worker" --job "$dir/JOB.json" "${resume[@]}" > "$dir/events.jsonl" 2> "$dir/stderr.txt" || rc=$?
    echo "$(date +%T) exit $rc: $(tail -c 300 "$dir/events.jsonl" | tr -d '\n' | cut -c1-200)"
  done
done
python3 "$(dirname "$0")/fit_validation.py" "$out"
