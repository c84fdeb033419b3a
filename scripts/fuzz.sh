#!/usr/bin/env bash
# libFuzzer on the scene parser and the grain CSV reader (clang, -fsanitize=fuzzer,address,undefined),
# each for a bounded time:   scripts/fuzz.sh [SECONDS per target, default 300]
# Needs clang and libFuzzer (Debian: apt-get install -y clang libclang-rt-14-dev). Build folder:
# build-fuzz/. Seeds: tests/stability/bad_inputs, every scene under scenes/ and the saved
# regressions. Crashing, leaking or hanging inputs are copied to
# tests/stability/fuzz_regressions/<target>/, which the ctests stability:fuzz_regressions:<target>
# (library entry point) and stability:fuzz_regressions:cli (kdem check: exit 2) replay in every
# normal build: commit them with the fix. Results of the runs so far: docs/robustness.md.
# Not in CI (run by hand; a nonzero exit means something was found).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
SECONDS_PER=${1:-300}
BUILD=${KDEM_FUZZ_BUILD:-$ROOT/build-fuzz}
KOKKOS=${KOKKOS_ROOT:-${Kokkos_ROOT:-$HOME/.cache/kdem/kokkos-3.4.01-openmp}}
CXX=${CXX:-clang++}
CC=${CC:-clang}
SAN="-fsanitize=address,undefined -fno-omit-frame-pointer -fsanitize=fuzzer-no-link"
cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DKokkos_ROOT="$KOKKOS" \
  -DCMAKE_CXX_COMPILER="$CXX" -DCMAKE_C_COMPILER="$CC" -DKDEM_FUZZ=ON -DKDEM_WERROR=OFF \
  -DCMAKE_CXX_FLAGS="$SAN" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
ninja -C "$BUILD" -j "${JOBS:-2}" kdem_fuzz_scene kdem_fuzz_grain_csv
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
found=0
for target in scene grain_csv; do
  exe=$(find "$BUILD" -name "kdem_fuzz_$target" -type f -perm -u+x | head -1)
  corpus="$BUILD/corpus/$target"
  artifacts="$BUILD/artifacts/$target/"
  mkdir -p "$corpus" "$artifacts"
  ext=toml
  [[ $target == scene ]] || ext=csv
  cp "$ROOT"/tests/stability/bad_inputs/*.$ext "$corpus"/ 2>/dev/null || true
  find "$ROOT/scenes" -name "*.$ext" -exec cp {} "$corpus"/ \; 2>/dev/null || true
  find "$ROOT/tests/stability/fuzz_regressions/$target" -type f ! -name ".*" -exec cp {} "$corpus"/ \; 2>/dev/null || true
  echo "[fuzz] $target for $SECONDS_PER s"
  "$exe" "$corpus" -max_total_time="$SECONDS_PER" -max_len=4096 -timeout=10 -rss_limit_mb=2048 \
    -artifact_prefix="$artifacts" -print_final_stats=1 || true
  for f in "$artifacts"*; do
    [[ -f $f ]] || continue
    cp "$f" "$ROOT/tests/stability/fuzz_regressions/$target/"
    echo "[fuzz] $target: saved $(basename "$f") to tests/stability/fuzz_regressions/$target/"
    found=1
  done
done
exit $found
