#!/usr/bin/env bash
# Configures and builds rheosweep into ${RHEO_BUILD_DIR:-build} (Release with debug info).
# RHEO_CMAKE_ARGS adds configure options, e.g. RHEO_CMAKE_ARGS=-DRHEO_WERROR=ON (CI).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${RHEO_BUILD_DIR:-$root/build}
"$root/scripts/bootstrap.sh" "$@"
generator=()
if command -v ninja >/dev/null 2>&1; then generator=(-G Ninja); fi
read -r -a extra <<<"${RHEO_CMAKE_ARGS:-}"
if [[ ! -f "$build/CMakeCache.txt" ]]; then
  cmake -S "$root" -B "$build" "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    ${extra[@]+"${extra[@]}"} >&2
elif ((${#extra[@]})); then
  cmake -S "$root" -B "$build" "${extra[@]}" >&2
fi
cmake --build "$build" -j "$(nproc)" >&2
