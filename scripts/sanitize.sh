#!/usr/bin/env bash
# AddressSanitizer + UndefinedBehaviorSanitizer build of kdem and its tests against the
# Serial/OpenMP Kokkos (Kokkos itself is not instrumented), then the unit tests (or the ctest
# options given):   scripts/sanitize.sh [ctest options, default: -L unit]
# Build folder: build-asan/ (KDEM_ASAN_BUILD overrides). Kokkos: KOKKOS_ROOT or the setup.sh cache.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${KDEM_ASAN_BUILD:-$ROOT/build-asan}
KOKKOS=${KOKKOS_ROOT:-${Kokkos_ROOT:-$HOME/.cache/kdem/kokkos-3.4.01-openmp}}
JOBS=${JOBS:-$(nproc)}
SAN="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
echo "[sanitize] configure $BUILD (Kokkos: $KOKKOS)"
cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DKokkos_ROOT="$KOKKOS" \
  -DCMAKE_CXX_FLAGS="$SAN" -DCMAKE_C_FLAGS="$SAN" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
echo "[sanitize] build (-j $JOBS)"
ninja -C "$BUILD" -j "$JOBS"
# Leaks: OpenMPI and the OpenMP runtime keep allocations until exit; leak checking is off.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=0:abort_on_error=0:strict_string_checks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export OMP_NUM_THREADS=1 OMP_PROC_BIND=false
if [[ $# -eq 0 ]]; then set -- -L unit; fi
echo "[sanitize] ctest $*"
ctest --test-dir "$BUILD" --output-on-failure -j "$JOBS" "$@"
