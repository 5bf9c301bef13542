#!/usr/bin/env bash
# Low-pressure validation (issue 16, docs/validation.md): the real worker at P = 1e-5 and 1e-6,
# N = 1000, frictionless spheres, with interval checkpoints on (the setting that used to burst
# the box). Each job runs rheosweep-worker directly on a JOB.json (one core each; hours of CPU at
# 1e-6: run it in the background) and prints I, mu, phi, Z, the status and the steps used.
#   bench/validation/low_pressure.sh WORKER OUTDIR [P=1e-5 MU="0.2 0.3" N=1000 MAX=4000000 SI=500 SEEDS="77"]
set -euo pipefail
worker=${1:?usage: low_pressure.sh WORKER OUTDIR}
out=${2:?usage: low_pressure.sh WORKER OUTDIR}
P=${P:-1e-5}; MU=${MU:-"0.2 0.3"}; N=${N:-1000}; MAX=${MAX:-4000000}; SI=${SI:-500}
SEEDS=${SEEDS:-77}; MIN=${MIN:-200000}; CKPT=${CKPT:-100000}
mkdir -p "$out"
for seed in $SEEDS; do
  for mu in $MU; do
    dir="$out/P${P}_mu${mu}_s${seed}"
    mkdir -p "$dir"
    cat > "$dir/JOB.json" <<JSON
{"schema": "rheosweep.job/1", "job_id": "lowP-$P-$mu-$seed", "N": $N, "P": $P, "mu_ext": $mu,
 "seed": $seed, "job_dir": ".",
 "run": {"sample_interval": $SI, "min_steps": $MIN, "max_steps": $MAX,
         "checkpoint_interval": $CKPT, "arrest_window_time": 20000, "progress_interval_s": 600}}
JSON
    ( cd "$dir" && /usr/bin/time -f "%e s wall" "$worker" --job JOB.json > events.jsonl 2> stderr.txt ) &
  done
done
wait
for dir in "$out"/P*; do
  python3 - "$dir" <<'PY'
import json, sys
d = sys.argv[1]
r = json.load(open(d + "/result.json"))
s = r["stats"]
f = lambda k: (s.get(k) or {}).get("mean"), lambda k: (s.get(k) or {}).get("err")
m, e = f
print(f"{d.split('/')[-1]}: status={r['status']} steps={r['steps']} strain={r.get('strain')} "
      f"transient={r.get('transient_steps')} I={m('I')}+-{e('I')} mu={m('mu')}+-{e('mu')} "
      f"phi={m('phi')}+-{e('phi')} Z={m('Z')} disturbances={len(r.get('disturbances', []))} reason={r['reason']!r}")
PY
done
