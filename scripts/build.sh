#!/usr/bin/env bash
# Configures and builds rheosweep into ${RHEO_BUILD_DIR:-build}.
# Usage: scripts/build.sh [--run-only] [--with-slurm]
#   --run-only  installs and builds only the two programs (rheosweep, rheosweep-worker): the
#               quick start. A new build folder is configured -O2 without debug information
#               (a third less compile time: 155 s against 213 s on 2 cores); a build folder
#               configured for the tests stays so.
#   otherwise   installs everything and builds every target, tests and benchmarks included
#               (a new build folder: RelWithDebInfo).
# RHEO_CMAKE_ARGS adds configure options, e.g. RHEO_CMAKE_ARGS=-DRHEO_WERROR=ON (CI).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${RHEO_BUILD_DIR:-$root/build}
run_only=0
for arg in "$@"; do [[ $arg == --run-only ]] && run_only=1; done
"$root/scripts/bootstrap.sh" "$@"
generator=()
if command -v ninja >/dev/null 2>&1; then generator=(-G Ninja); fi
read -r -a extra <<<"${RHEO_CMAKE_ARGS:-}"
configured_for_tests=0
if [[ -f "$build/CMakeCache.txt" ]] && grep -q '^RHEO_BUILD_TESTS:BOOL=ON' "$build/CMakeCache.txt"; then
  configured_for_tests=1
fi
if ((run_only)); then
  if [[ ! -f "$build/CMakeCache.txt" ]]; then
    cmake -S "$root" -B "$build" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release \
      -DCMAKE_CXX_FLAGS_RELEASE="-O2 -DNDEBUG" -DCMAKE_C_FLAGS_RELEASE="-O2 -DNDEBUG" \
      -DRHEO_BUILD_TESTS=OFF -DRHEO_BUILD_BENCH=OFF ${extra[@]+"${extra[@]}"} >&2
  elif ((${#extra[@]})); then
    cmake -S "$root" -B "$build" "${extra[@]}" >&2
  fi
  cmake --build "$build" -j "$(nproc)" --target rheosweep rheosweep-worker >&2
  exit 0
fi
if [[ ! -f "$build/CMakeCache.txt" ]]; then
  cmake -S "$root" -B "$build" "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    ${extra[@]+"${extra[@]}"} >&2
elif ((!configured_for_tests)) || ((${#extra[@]})); then
  cmake -S "$root" -B "$build" -DRHEO_BUILD_TESTS=ON -DRHEO_BUILD_BENCH=ON \
    ${extra[@]+"${extra[@]}"} >&2
fi
cmake --build "$build" -j "$(nproc)" >&2
