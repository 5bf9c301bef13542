#!/usr/bin/env bash
# Scale benchmark (issue 8, item 15): a campaign of JOBS jobs (default 100000). Prints the wall
# time of `rheosweep plan` on a fresh database, and of `rheosweep run` from its start to the
# start of its first worker (a stub that notes the time and exits 75, "checkpointed"; the run
# is then stopped with SIGINT), then `plan --db` and `status` against that database. Targets:
# plan under 2 s, first worker under 5 s.
#
# Usage: bench/scale/bench_scale.sh BUILD_DIR [JOBS]
set -euo pipefail
build=${1:?usage: bench_scale.sh BUILD_DIR [JOBS]}
jobs=${2:-100000}
rheosweep=$(realpath "$build/orchestrator/cli/rheosweep")
[[ -x $rheosweep ]] || rheosweep=$(realpath "$build/rheosweep")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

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

t0=$(now)
"$rheosweep" plan "$work/campaign.json" --db "$work/run.db" > /dev/null
t1=$(now)
echo "plan against that database: $(echo "$t1 - $t0" | bc) s"
t0=$(now)
"$rheosweep" status --db "$work/run.db" > /dev/null
t1=$(now)
echo "status of that database: $(echo "$t1 - $t0" | bc) s"
