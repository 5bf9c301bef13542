#!/usr/bin/env bash
# Installs the Debian packages rheosweep needs (idempotent; as root or with sudo).
# Usage: scripts/bootstrap.sh [--run-only] [--with-slurm]
#   --run-only    only what building and running the two programs needs (the quick start):
#                 no test framework, no browser, no `lmp` binary, no GNU parallel
#   --with-slurm  also slurm-wlm and munge (the Slurm tests)
set -euo pipefail
run_packages=(
  build-essential cmake ninja-build pkg-config
  liblammps-dev openmpi-bin libopenmpi-dev
  libsqlite3-dev sqlite3 nlohmann-json3-dev libvalijson-dev libzstd-dev
  libboost-dev libboost-filesystem-dev libspdlog-dev libfmt-dev libcli11-dev
  libgsl-dev gnuplot-nox python3
)
test_packages=(git lammps libgtest-dev libgmock-dev parallel chromium clang-format clang-tidy)
packages=("${run_packages[@]}")
with_tests=1
for arg in "$@"; do
  case $arg in
    --run-only) with_tests=0 ;;
    --with-slurm) packages+=(slurm-wlm munge) ;;
    *) echo "bootstrap: unknown option $arg (expected --run-only or --with-slurm)" >&2; exit 2 ;;
  esac
done
if ((with_tests)); then packages+=("${test_packages[@]}"); fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]} == 0)); then exit 0; fi
SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO=sudo; fi
echo "bootstrap: installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
