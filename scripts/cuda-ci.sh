#!/usr/bin/env bash
# The CUDA variant in CI (.ci/run with KDEM_CI_CUDA=1; needs nvcc, no GPU needed):
#   1. scripts/setup.sh --cuda with KDEM_CUDA_TARGETS=all: the patched CUDA Kokkos (cached, see
#      setup.sh), then the whole project and its tests compiled and linked with nvcc in build-cuda/.
#   2. ctest in build-cuda/: without a GPU every test labelled gpu must be reported Skipped (none
#      may pass: no test that starts Kokkos can run without a device), the others must pass.
#      With a GPU the gpu tests run and must pass.
set -euo pipefail
shopt -s inherit_errexit
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD="$ROOT/build-cuda"
JOBS=${KDEM_JOBS:-$(nproc 2>/dev/null || echo 2)}

KDEM_CUDA_TARGETS=all "$ROOT/scripts/setup.sh" --cuda "$@" < /dev/null

export OMP_NUM_THREADS=1 OMP_PROC_BIND=false OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
echo "[cuda-ci] + ctest --test-dir build-cuda -LE gpu (tests that need no device)"
ctest --test-dir "$BUILD" -LE gpu -j "$JOBS" --output-on-failure
echo "[cuda-ci] + ctest --test-dir build-cuda -L gpu"
if "$BUILD/tests/kdem_device_run" --probe; then
  ctest --test-dir "$BUILD" -L gpu -j "$JOBS" --output-on-failure
else
  log=$(mktemp)
  ctest --test-dir "$BUILD" -L gpu -j "$JOBS" --output-on-failure | tee "$log" | grep -v 'Skipped' || true
  total=$(grep -cE '^ *[0-9]+/[0-9]+ Test +#' "$log" || true)
  skipped=$(grep -cE '^ *[0-9]+/[0-9]+ Test +#.*\*\*\*Skipped' "$log" || true)
  rm -f "$log"
  echo "[cuda-ci] no CUDA device: $skipped of $total gpu tests skipped"
  [[ "$total" -gt 0 && "$skipped" -eq "$total" ]] ||
    { echo "[cuda-ci] error: without a GPU every gpu test must be skipped" >&2; exit 1; }
fi
