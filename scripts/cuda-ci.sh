#!/usr/bin/env bash
# The CUDA variant in CI (.ci/run step "CUDA build + skip check"; needs nvcc, no GPU needed):
#   1. scripts/setup.sh --cuda --no-build: apt, then the patched CUDA Kokkos (cached by its stamp
#      in ~/.cache/kdem/kokkos-3.4.01-cuda-ampere80, built from scratch otherwise).
#   2. scripts/setup.sh --cuda --no-apt with KDEM_CUDA_TARGETS=all: configure build-cuda/ and
#      compile and link the whole project and its tests with nvcc.
#   3. ctest in build-cuda/ on the tests that need no device (label gpu excluded): must pass,
#      and none may be reported Skipped (that would be a device test without the label).
#   4. ctest -L gpu: without a GPU every test labelled gpu must be reported Skipped (none may
#      pass: no test that starts Kokkos can run without a device); with a GPU they run and must
#      pass.
# Each step prints its wall time and its CPU time (user + system of every process it ran, from
# the shell's reaped-children counters), and a table at the end (docs/performance.md, "CI budget").
#   KDEM_JOBS: parallel jobs (default: nproc).
set -euo pipefail
shopt -s inherit_errexit
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD="$ROOT/build-cuda"
JOBS=${KDEM_JOBS:-$(nproc 2>/dev/null || echo 2)}
TICK=$(getconf CLK_TCK)
declare -a TIMINGS=()

# User + system clock ticks of this shell and every child it has waited for.
cpu_ticks() {
  local s
  s=$(</proc/$$/stat)
  s=${s##*) }
  # shellcheck disable=SC2086
  set -- $s
  echo $(( ${12} + ${13} + ${14} + ${15} ))
}

step() {  # step NAME COMMAND...
  local name=$1 t0=$SECONDS c0
  shift
  c0=$(cpu_ticks)
  echo "[cuda-ci] === $name"
  "$@"
  local wall=$((SECONDS - t0)) cpu=$((($(cpu_ticks) - c0) / TICK))
  TIMINGS+=("$(printf '%-40s wall %5d s   CPU %5d s' "$name" "$wall" "$cpu")")
  echo "[cuda-ci] === $name: ok, wall $wall s, CPU $cpu s"
}

report() {
  local rc=$? t
  echo "[cuda-ci] timings (jobs $JOBS):"
  for t in "${TIMINGS[@]}"; do echo "[cuda-ci]   $t"; done
  [[ $rc -eq 0 ]] || echo "[cuda-ci] FAILED (exit $rc)"
}
trap report EXIT

# The tests outside label gpu must pass, and none may be skipped: a skipped one needs the device
# but lacks the label (it happened to every test with a ';' in its name before the label script
# of tests/CMakeLists.txt put such names together again).
tests_without_gpu_label() {
  local log rc=0
  log=$(mktemp "${TMPDIR:-/tmp}/kdem-cuda-ci.XXXXXX")
  ctest --test-dir "$BUILD" -LE gpu -j "$JOBS" --output-on-failure > "$log" 2>&1 || rc=$?
  cat "$log"
  if grep -qE '^ *[0-9]+/[0-9]+ Test +#.*\*\*\*Skipped' "$log"; then
    echo "[cuda-ci] error: tests without label gpu were skipped (they need the device: label them)" >&2
    rc=1
  fi
  rm -f "$log"
  return "$rc"
}

gpu_tests_without_device() {
  local log total skipped
  log=$(mktemp "${TMPDIR:-/tmp}/kdem-cuda-ci.XXXXXX")
  ctest --test-dir "$BUILD" -L gpu -j "$JOBS" --output-on-failure > "$log" 2>&1 || true
  grep -v 'Skipped' "$log" || true
  total=$(grep -cE '^ *[0-9]+/[0-9]+ Test +#' "$log" || true)
  skipped=$(grep -cE '^ *[0-9]+/[0-9]+ Test +#.*\*\*\*Skipped' "$log" || true)
  rm -f "$log"
  echo "[cuda-ci] no CUDA device: $skipped of $total gpu tests skipped"
  [[ "$total" -gt 0 && "$skipped" -eq "$total" ]] ||
    { echo "[cuda-ci] error: without a GPU every gpu test must be skipped" >&2; return 1; }
}

step "setup: apt + CUDA Kokkos" "$ROOT/scripts/setup.sh" --cuda --no-build --jobs "$JOBS" "$@" < /dev/null
step "configure + nvcc build (all targets)" \
  env KDEM_CUDA_TARGETS=all "$ROOT/scripts/setup.sh" --cuda --no-apt --jobs "$JOBS" "$@" < /dev/null

export OMP_NUM_THREADS=1 OMP_PROC_BIND=false OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
step "ctest -LE gpu (no device needed)" tests_without_gpu_label
if "$BUILD/tests/kdem_device_run" --probe; then
  step "ctest -L gpu (on the GPU)" ctest --test-dir "$BUILD" -L gpu -j "$JOBS" --output-on-failure
else
  step "ctest -L gpu (all must be skipped)" gpu_tests_without_device
fi
