#!/usr/bin/env bash
# CTest fixture around scripts/slurm-up.sh / slurm-down.sh: one Slurm for all Slurm tests of a
# ctest run, stopped at the end only if this fixture started it (its pids are recorded in
# STATE_DIR, which is private to this build tree).
#   slurm-fixture.sh up|down STATE_DIR
# `up` without root and without a running Slurm succeeds (the tests then skip with a message),
# unless CI=true or RHEO_REQUIRE_SLURM=1: then it fails, and so do the tests.
set -uo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
export RHEO_SLURM_STATE_DIR=$2
case $1 in
  up)
    "$here/scripts/slurm-up.sh"
    status=$?
    if ((status == 3)) && [[ ${CI:-} != true && ${RHEO_REQUIRE_SLURM:-} != 1 ]]; then
      echo "slurm-fixture: no Slurm and not root: the Slurm tests will skip" >&2
      exit 0
    fi
    exit $status ;;
  down) exec "$here/scripts/slurm-down.sh" ;;
  *) echo "usage: slurm-fixture.sh up|down STATE_DIR" >&2; exit 2 ;;
esac
