#!/usr/bin/env bash
# Builds kdem if needed and runs the test suite:  scripts/test.sh [ctest options]
#   scripts/test.sh                 everything (unit, verification, mpi, install)
#   scripts/test.sh -L unit         one label;  scripts/test.sh -R neighbor  by name
#   scripts/test.sh -LE install     all but the ~1 minute install/find_package test
#   scripts/test.sh --preset debug  the Debug build in build-debug/ (bounds-checking Kokkos)
#
# Tests run side by side (ctest -j, default: the number of cores) with one OpenMP thread per
# test process unless a test asks for more (kdem_add_test ... THREADS n); OMP_PROC_BIND stays
# off so that parallel tests are not pinned to the same core. A missing build/ (fresh clone)
# is set up with scripts/setup.sh first; an existing one is brought up to date.
set -euo pipefail
shopt -s inherit_errexit  # a failing command inside $(...) fails the script too
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
PRESET=release
if [[ "${1:-}" == --preset ]]; then
  PRESET=${2:?--preset needs a name}
  shift 2
fi
BUILD="$ROOT/build"
[[ "$PRESET" == release ]] || BUILD="$ROOT/build-$PRESET"
JOBS=${KDEM_TEST_JOBS:-${KDEM_JOBS:-$(nproc 2>/dev/null || echo 2)}}

log() { echo "[test] $*"; }

if [[ ! -f "$BUILD/CMakeCache.txt" || ! -f "$BUILD/build.ninja" ]]; then
  log "no configured build in ${BUILD#"$ROOT"/}/: running scripts/setup.sh --preset $PRESET"
  "$ROOT/scripts/setup.sh" --preset "$PRESET"
else
  log "+ cmake --build ${BUILD#"$ROOT"/} -j $JOBS"
  cmake --build "$BUILD" -j "$JOBS"
fi

# Defaults for tests that do not set their own (kdem_add_test sets OMP_NUM_THREADS per test).
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-1}
export OMP_PROC_BIND=${OMP_PROC_BIND:-false}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1

log "+ ctest --test-dir ${BUILD#"$ROOT"/} --output-on-failure -j $JOBS $*"
ctest --test-dir "$BUILD" --output-on-failure -j "$JOBS" "$@"
