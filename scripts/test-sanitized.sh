#!/usr/bin/env bash
# The unit and fake-worker tests once more under AddressSanitizer + UndefinedBehaviorSanitizer
# (CMake option RHEO_SANITIZE), in a second build tree ${RHEO_SANITIZE_BUILD_DIR:-build-asan}.
# Builds only what those tests need: no LAMMPS worker, no benchmarks; the LAMMPS and Slurm
# tests do not run here; every other test does, the hostile-input and batch-script tests
# included. Warnings are errors here too. Extra arguments go to ctest.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${RHEO_SANITIZE_BUILD_DIR:-$root/build-asan}
"$root/scripts/bootstrap.sh"
generator=()
if command -v ninja >/dev/null 2>&1; then generator=(-G Ninja); fi
if [[ ! -f "$build/CMakeCache.txt" ]]; then
  cmake -S "$root" -B "$build" "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DRHEO_SANITIZE=ON -DRHEO_BUILD_BENCH=OFF -DRHEO_WERROR=ON >&2
elif ! grep -q '^RHEO_WERROR:BOOL=ON' "$build/CMakeCache.txt"; then
  cmake -S "$root" -B "$build" -DRHEO_WERROR=ON >&2
fi
targets=(common_tests worker_unit_tests campaign_tests placement_tests store_tests sched_tests
         local_executor_tests run_tests analysis_tests cli_tests hostile_tests
         batch_script_tests report_browser_tests)
cmake --build "$build" -j "$(nproc)" --target "${targets[@]}" >&2
# detect_leaks stays on; abort_on_error makes a report fail the test with a core-less abort.
export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=1:detect_stack_use_after_return=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
cd "$build"
# Executables not built above are listed by CTest as *_NOT_BUILT; the Slurm fixture and tests
# and the LAMMPS end-to-end tests are the normal tree's.
ctest --output-on-failure --timeout 600 -j 2 -E '_NOT_BUILT|^slurm|Slurm' "$@"
