#!/usr/bin/env bash
# The whole test suite: installs what is missing (Slurm and munge included), builds, starts a
# one-node Slurm when running as root (the Slurm tests start it themselves too, and stop what
# they started), and runs CTest. Extra arguments go to ctest.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${RHEO_BUILD_DIR:-$root/build}
"$root/scripts/build.sh" --with-slurm
cd "$build"
ctest --output-on-failure --timeout 600 -j 2 "$@"
