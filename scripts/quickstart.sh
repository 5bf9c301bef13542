#!/usr/bin/env bash
# The main job: installs what is missing, builds, runs the quickstart campaign with the real
# LAMMPS worker on all local cores, prints the `points` table, and writes the report
# (DB-report/index.html).
#   scripts/quickstart.sh [DB]        (default DB: quickstart.db in the current directory)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${RHEO_BUILD_DIR:-$root/build}
db=${1:-quickstart.db}
"$root/scripts/build.sh" --run-only
rs="$build/orchestrator/cli/rheosweep"
"$rs" plan "$root/campaigns/quickstart.json" --db "$db"
"$rs" run "$root/campaigns/quickstart.json" --db "$db" -j "$(nproc)"
"$rs" status --db "$db"
"$rs" query --db "$db" "SELECT P, N, mu_ext, n_realizations, usable, round(I, 5) AS I, round(mu, 4) AS mu, round(phi, 4) AS phi, round(Z, 2) AS Z, round(a_c, 3) AS a_c, round(N1_P, 3) AS N1_P, round(N0_P, 3) AS N0_P FROM points ORDER BY P, N, mu_ext"
"$rs" fit --db "$db"
"$rs" report --db "$db" --out "${db%.db}-report"
echo "report: $(cd "${db%.db}-report" && pwd)/index.html"
