#!/usr/bin/env bash
# Installs the Debian packages rheosweep needs to build, test and run (idempotent; as root or
# with sudo). Usage: scripts/bootstrap.sh [--with-slurm]
set -euo pipefail
packages=(
  build-essential cmake ninja-build pkg-config git
  liblammps-dev lammps openmpi-bin libopenmpi-dev
  libsqlite3-dev sqlite3 nlohmann-json3-dev libvalijson-dev
  libboost-dev libboost-filesystem-dev libspdlog-dev libfmt-dev libcli11-dev
  libgtest-dev libgmock-dev parallel python3 gnuplot-nox libgsl-dev chromium
)
if [[ "${1:-}" == "--with-slurm" ]]; then packages+=(slurm-wlm munge); fi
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
