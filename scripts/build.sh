#!/usr/bin/env bash
# Configures and builds rheosweep into ${RHEO_BUILD_DIR:-build} (Release with debug info).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${RHEO_BUILD_DIR:-$root/build}
"$root/scripts/bootstrap.sh" "$@"
generator=()
if command -v ninja >/dev/null 2>&1; then generator=(-G Ninja); fi
if [[ ! -f "$build/CMakeCache.txt" ]]; then
  cmake -S "$root" -B "$build" "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo >&2
fi
cmake --build "$build" -j "$(nproc)" >&2
