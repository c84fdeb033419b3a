#!/usr/bin/env bash
# One checking build: Debug (-O1 -g) with AddressSanitizer + UndefinedBehaviorSanitizer, linked
# against the bounds-checking Kokkos of the debug preset (Kokkos_ENABLE_DEBUG_BOUNDS_CHECK: an
# out-of-range View access aborts naming the View), Serial + OpenMP; then the unit tests (or the
# ctest options given):   scripts/sanitize.sh [ctest options, default: -L unit]
# Build folder: build-asan/ (KDEM_ASAN_BUILD overrides). Kokkos: KOKKOS_ROOT, or the debug
# Kokkos that `scripts/setup.sh --preset debug --no-build` builds (kokkos-3.4.01-openmp-debug in
# the setup cache; built here when missing). Kokkos itself is not instrumented by ASan.
# CI runs it (.ci/run, step "asan+ubsan+bounds").
set -euo pipefail
shopt -s inherit_errexit
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${KDEM_ASAN_BUILD:-$ROOT/build-asan}
CACHE=${KDEM_CACHE:-$HOME/.cache/kdem}
KOKKOS=${KOKKOS_ROOT:-$CACHE/kokkos-3.4.01-openmp-debug}
JOBS=${JOBS:-$(nproc)}
if [[ -z "${KOKKOS_ROOT:-}" && ! -f "$KOKKOS/.kdem-stamp" ]]; then
  echo "[sanitize] no bounds-checking Kokkos in $KOKKOS: scripts/setup.sh --preset debug --no-build"
  "$ROOT/scripts/setup.sh" --preset debug --no-build --no-apt
fi
SAN="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
echo "[sanitize] configure $BUILD (Debug -O1, ASan+UBSan, Kokkos: $KOKKOS)"
# ccache, when installed (KDEM_CCACHE=0 turns it off): paths under the checkout are hashed
# relative to it and the build folder is left out of the hash, so a fresh clone elsewhere (CI)
# reuses an earlier clone's objects (their debug information then names that clone's folder).
LAUNCHER=()
if [[ "${KDEM_CCACHE:-auto}" != 0 ]] && command -v ccache >/dev/null; then
  LAUNCHER=(-DCMAKE_CXX_COMPILER_LAUNCHER="env;CCACHE_BASEDIR=$ROOT;CCACHE_NOHASHDIR=1;ccache")
fi
cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Debug -DKokkos_ROOT="$KOKKOS" \
  "${LAUNCHER[@]}" \
  -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g" -DCMAKE_C_FLAGS_DEBUG="-O1 -g" \
  -DCMAKE_CXX_FLAGS="$SAN" -DCMAKE_C_FLAGS="$SAN" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
if [[ $# -eq 0 ]]; then set -- -L unit; fi
# Build only the tests of the selected folder (ninja's tests/<label>/all, with the library and
# the kdem driver) when the options are exactly "-L <label>" and tests/<label>/ exists (CI: -L
# unit); otherwise, or with KDEM_ASAN_ALL=1, everything. (Catch2 test cases are discovered
# after their executable is built, so ctest cannot list them before the build.)
targets=()
if [[ "${KDEM_ASAN_ALL:-0}" != 1 && $# -eq 2 && "$1" == -L && -d "$ROOT/tests/$2" ]]; then
  targets=("tests/$2/all" "drivers/all")
fi
echo "[sanitize] build (-j $JOBS): ${targets[*]:-all}"
ninja -C "$BUILD" -j "$JOBS" "${targets[@]}"
# Leaks: OpenMPI and the OpenMP runtime keep allocations until exit; leak checking is off.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=0:abort_on_error=0:strict_string_checks=1:detect_stack_use_after_return=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export OMP_NUM_THREADS=1 OMP_PROC_BIND=false
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
echo "[sanitize] ctest $*"
ctest --test-dir "$BUILD" --output-on-failure -j "$JOBS" "$@"
