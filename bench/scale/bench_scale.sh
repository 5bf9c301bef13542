#!/usr/bin/env bash
# Scale benchmark (issue 8, item 15): a campaign of JOBS jobs (default 100000). Prints the wall
# time of `rheosweep plan` on a fresh database, and of `rheosweep run` from its start to the
# start of its first worker (a stub that notes the time and exits 75, "checkpointed"; the run
# is then stopped with SIGINT), then `plan --db` and `status` against that database (best of
# three each). With SAMPLES (e.g. 10000000), SAMPLES / 1000 of the jobs are then marked done,
# each with a result and 1,000 samples, and `plan --db` and `status` are timed again on that
# database (a few GB, in the temporary folder). Targets (issue 20): status under 0.1 s and
# plan --db under 1 s at 10^5 jobs and 10^7 samples, the first worker under 3 s.
#
# Usage: bench/scale/bench_scale.sh BUILD_DIR [JOBS] [SAMPLES]
set -euo pipefail
build=${1:?usage: bench_scale.sh BUILD_DIR [JOBS]}
jobs=${2:-100000}
samples=${3:-0}
rheosweep=$(realpath "$build/orchestrator/cli/rheosweep")
[[ -x $rheosweep ]] || rheosweep=$(realpath "$build/rheosweep")
work=$(mktemp -d)
# KEEP=1 keeps the databases (the folder is printed).
if [[ -n ${KEEP:-} ]]; then echo "work folder: $work"; else trap 'rm -rf "$work"' EXIT; fi

# 100 states x 100 mu_ext x (jobs / 10000) realizations.
realizations=$(( jobs / 10000 ))
(( realizations >= 1 )) || realizations=1
python3 - "$work/campaign.json" "$realizations" <<'PY'
import json, sys
states = [{"P": 1e-4 * (1 + i), "N": 300, "mu_ext": [round(0.1 + 0.004 * k, 4) for k in range(100)]}
          for i in range(100)]
json.dump({"name": "scale", "seed": 1, "realizations": int(sys.argv[2]),
           "run": {"min_steps": 1000, "max_steps": 2000}, "states": states}, open(sys.argv[1], "w"))
PY

cat > "$work/first-worker.sh" <<'SH'
#!/bin/sh
date +%s.%N >> "$BENCH_FIRST_WORKER"
exit 75
SH
chmod +x "$work/first-worker.sh"

now() { date +%s.%N; }

t0=$(now)
"$rheosweep" plan "$work/campaign.json" --db "$work/plan.db" > /dev/null
t1=$(now)
echo "plan of $(( realizations * 10000 )) jobs (fresh database): $(echo "$t1 - $t0" | bc) s"

export BENCH_FIRST_WORKER="$work/first-worker.times"
t0=$(now)
"$rheosweep" run "$work/campaign.json" --db "$work/run.db" --worker "$work/first-worker.sh" \
  -j 1 > "$work/run.log" 2>&1 &
pid=$!
while [[ ! -s $BENCH_FIRST_WORKER ]]; do
  if ! kill -0 "$pid" 2>/dev/null; then echo "run ended before a worker started:"; tail "$work/run.log"; exit 1; fi
  sleep 0.01
done
t1=$(head -1 "$BENCH_FIRST_WORKER")
kill -INT "$pid"; wait "$pid" || true
echo "run to its first worker (fresh database): $(echo "$t1 - $t0" | bc) s"

: > "$BENCH_FIRST_WORKER"
t0=$(now)
"$rheosweep" run "$work/campaign.json" --db "$work/run.db" --worker "$work/first-worker.sh" \
  -j 1 > "$work/run2.log" 2>&1 &
pid=$!
while [[ ! -s $BENCH_FIRST_WORKER ]]; do
  if ! kill -0 "$pid" 2>/dev/null; then echo "second run ended before a worker started:"; tail "$work/run2.log"; exit 1; fi
  sleep 0.01
done
t1=$(head -1 "$BENCH_FIRST_WORKER")
kill -INT "$pid"; wait "$pid" || true
echo "run to its first worker (same database again): $(echo "$t1 - $t0" | bc) s"

# Best of three: the machine is shared.
best_of_three() {
  local best="" t0 t1 d
  for _ in 1 2 3; do
    t0=$(now)
    "$@" > /dev/null
    t1=$(now)
    d=$(echo "$t1 - $t0" | bc)
    if [[ -z $best ]] || (( $(echo "$d < $best" | bc) )); then best=$d; fi
  done
  echo "$best"
}
echo "plan against that database: $(best_of_three "$rheosweep" plan "$work/campaign.json" --db "$work/run.db") s"
echo "status of that database: $(best_of_three "$rheosweep" status --db "$work/run.db") s"

(( samples > 0 )) || exit 0
t0=$(now)
python3 - "$work/run.db" "$samples" "$work/series.csv" <<'PY'
import random, sqlite3, sys
db, samples, series = sys.argv[1], int(sys.argv[2]), sys.argv[3]
per_job = 1000
con = sqlite3.connect(db)
con.execute("PRAGMA journal_mode = WAL")
con.execute("PRAGMA synchronous = OFF")
jobs = [r[0] for r in con.execute(
    "SELECT job_id FROM jobs WHERE status = 'pending' ORDER BY job_id LIMIT ?",
    (samples // per_job,))]
rng = random.Random(1)
with con:
    for job in jobs:
        cur = con.execute("INSERT INTO attempts (job_id, started_at, ended_at, executor, outcome)"
                          " VALUES (?, 'then', 'then', 'local', 'result')", (job,))
        con.execute("UPDATE jobs SET status = 'done', attempts = 1 WHERE job_id = ?", (job,))
        con.execute("INSERT INTO results (job_id, attempt_id, status, converged, steps, wall_s,"
                    " series_samples, recorded_at, \"I\", strain, raw) VALUES"
                    " (?, ?, 'done', 1, 200000, 60, ?, 'then', ?, ?, '{}')",
                    (job, cur.lastrowid, per_job, 10 ** rng.uniform(-3, -1), rng.uniform(1, 5)))
# One series of per_job samples whose measured columns are random (as incompressible as the
# mantissas of real ones); bench_series --fill stores it as the series of every job above.
columns = ["step", "time", "phi", "Z", "fabric_xx", "fabric_yy", "fabric_zz", "fabric_xy",
           "fabric_xz", "fabric_yz", "ke", "lx", "ly", "lz", "xy", "xz", "yz", "sigma_xx",
           "sigma_yy", "sigma_zz", "sigma_xy", "sigma_xz", "sigma_yz"]
with open(series, "w") as f:
    f.write(",".join(columns) + "\n")
    for k in range(per_job):
        values = [100 * (k + 1), 0.5 * (k + 1)] + [rng.uniform(0.5, 1.5) for _ in columns[2:]]
        f.write(",".join(repr(v) for v in values) + "\n")
print(f"{len(jobs)} jobs done")
PY
"$build/bench/series/bench_series" --fill "$work/run.db" "$work/series.csv"
t1=$(now)
echo "filled in $(echo "$t1 - $t0" | bc) s; database $(du -h "$work/run.db" | cut -f1)"
echo "plan against that database: $(best_of_three "$rheosweep" plan "$work/campaign.json" --db "$work/run.db") s"
echo "status of that database: $(best_of_three "$rheosweep" status --db "$work/run.db") s"
