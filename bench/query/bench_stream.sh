#!/usr/bin/env bash
# Streaming benchmark (issue 8, item 13): peak memory (max RSS) and wall time of `query --format
# csv` over N generated rows (default 10^7) and of `export` of the runs view of a 10^5-job
# database (made by `run` with a stub worker that stops it at once). Memory must not grow with
# the number of rows: compare N = 10^6 and 10^7.
#
# Usage: bench/query/bench_stream.sh BUILD_DIR [ROWS]
set -euo pipefail
build=${1:?usage: bench_stream.sh BUILD_DIR [ROWS]}
rows=${2:-10000000}
rheosweep=$(realpath "$build/orchestrator/cli/rheosweep")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

python3 - "$work/campaign.json" <<'PY'
import json, sys
states = [{"P": 1e-4 * (1 + i), "N": 300, "mu_ext": [round(0.1 + 0.004 * k, 4) for k in range(100)]}
          for i in range(100)]
json.dump({"name": "stream", "seed": 1, "realizations": 10,
           "run": {"min_steps": 1000, "max_steps": 2000}, "states": states}, open(sys.argv[1], "w"))
PY
printf '#!/bin/sh\nkill -INT $PPID\nexit 75\n' > "$work/stop.sh"
chmod +x "$work/stop.sh"
"$rheosweep" run "$work/campaign.json" --db "$work/s.db" --worker "$work/stop.sh" -j 1 \
  > "$work/run.log" 2>&1 || true

measure() {  # LABEL CMD...: wall time and max RSS of CMD, its stdout to /dev/null
  python3 - "$@" <<'PY'
import resource, subprocess, sys, time
label, cmd = sys.argv[1], sys.argv[2:]
t0 = time.monotonic()
rc = subprocess.run(cmd, stdout=subprocess.DEVNULL).returncode
wall = time.monotonic() - t0
rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
print(f"{label}: {wall:.2f} s, max RSS {rss:.0f} MiB (exit {rc})")
PY
}
cte="WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM c WHERE x < $rows) SELECT x, x * 0.5 AS half FROM c"
measure "query --format csv, $rows rows" "$rheosweep" query --db "$work/s.db" "$cte" --format csv --max-rows 0
measure "query --format json, $rows rows" "$rheosweep" query --db "$work/s.db" "$cte" --format json --max-rows 0
measure "export --view runs (csv, 10^5 rows) to stdout" "$rheosweep" export --db "$work/s.db" --format csv
measure "export --view runs (json, 10^5 rows) --out FILE" "$rheosweep" export --db "$work/s.db" --format json --out "$work/runs.json"
# For comparison, the one format that still collects its rows (column widths need them all).
measure "query --format table (collected), $rows rows" "$rheosweep" query --db "$work/s.db" "$cte" --max-rows 0
