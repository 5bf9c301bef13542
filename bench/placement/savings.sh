#!/usr/bin/env bash
# Measured savings of adaptive stopping and target-I placement (by hand, about 45 min on 2
# cores; figures go to docs/benchmarks.md).
#   bench/placement/savings.sh RHEOSWEEP WORKER OUTDIR
# Runs bench/placement/paper-grid.json (the paper's mu_ext grid of four states, one
# realization) and bench/placement/targets.json (the same states, five I targets, three
# realizations) with the real worker, then prints the comparison (savings.py).
# Both runs resume when interrupted: run the same command again.
set -euo pipefail
rheosweep=${1:?usage: savings.sh RHEOSWEEP WORKER OUTDIR}
worker=${2:?usage: savings.sh RHEOSWEEP WORKER OUTDIR}
out=${3:?usage: savings.sh RHEOSWEEP WORKER OUTDIR}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
mkdir -p "$out"
cores=${CORES:-$(nproc)}
"$rheosweep" run "$here/paper-grid.json" --db "$out/grid.db" --worker "$worker" -j "$cores"
"$rheosweep" run "$here/targets.json" --db "$out/targets.db" --worker "$worker" -j "$cores"
python3 "$here/savings.py" "$out/grid.db" "$out/targets.db" | tee "$out/savings.txt"
