#!/usr/bin/env bash
# The main job: installs what is missing, builds, runs the quickstart campaign with the real
# LAMMPS worker on all local cores, and prints the `points` table.
#   scripts/quickstart.sh [DB]        (default DB: quickstart.db in the current directory)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${RHEO_BUILD_DIR:-$root/build}
db=${1:-quickstart.db}
"$root/scripts/build.sh"
rs="$build/orchestrator/cli/rheosweep"
"$rs" plan "$root/campaigns/quickstart.json" --db "$db"
"$rs" run "$root/campaigns/quickstart.json" --db "$db" -j "$(nproc)"
"$rs" status --db "$db"
"$rs" query --db "$db" "SELECT P, N, mu_ext, n_realizations, usable, printf('%.3g', I) AS I, printf('%.4f', mu) AS mu, printf('%.4f', phi) AS phi, printf('%.2f', Z) AS Z, printf('%.3f', beta) AS beta FROM points ORDER BY P, N, mu_ext"
