#!/usr/bin/env bash
# Style gates of CI (docs/development.md): every tracked C++ file as clang-format would write
# it (.clang-format), and clang-tidy (.clang-tidy) clean on every source file of the build
# tree ${RHEO_BUILD_DIR:-build} (its compile_commands.json). Exit 1 with the findings.
#   scripts/check-style.sh [--format-only]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
mapfile -t files < <(git ls-files '*.cpp' '*.hpp')
echo "clang-format: ${#files[@]} files" >&2
clang-format --dry-run -Werror "${files[@]}"
[[ ${1:-} == --format-only ]] && exit 0
build=${RHEO_BUILD_DIR:-$root/build}
[[ -f $build/compile_commands.json ]] || { echo "no $build/compile_commands.json: build first" >&2; exit 1; }
mapfile -t sources < <(git ls-files '*.cpp')
echo "clang-tidy: ${#sources[@]} files" >&2
# One process per file, two at a time; any finding fails (WarningsAsErrors: '*').
printf '%s\n' "${sources[@]}" |
  xargs -P "$(nproc)" -n 1 clang-tidy -p "$build" --quiet --warnings-as-errors='*' 2>/dev/null
