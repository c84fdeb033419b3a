#!/usr/bin/env bash
# Sets up everything kdem needs on Debian 12 and builds it (Release, build/drivers/kdem).
#
#   scripts/setup.sh [--kokkos PATH] [--no-apt] [--no-build] [--jobs N] [--preset release|debug]
#                    [--cuda]
#
# Steps (each one is skipped when already done, so reruns take seconds):
#   1. apt: the Debian packages below, plus Catch2 v3 from bookworm-backports. The backports
#      entry is derived from the machine's own Debian apt source (same archive URI).
#   2. Kokkos 3.4.01 (Serial+OpenMP, static, PIC, C++17) built from the pykokkos-base 0.0.7
#      sdist on PyPI (fetched with `pip download` from a venv of Debian's python3 that holds
#      exactly the hash-pinned tools of scripts/kokkos-fetch-requirements.txt; the sdist itself
#      is sha256-checked) into a cached prefix outside the tree:
#      ${KDEM_KOKKOS_PREFIX:-$HOME/.cache/kdem/kokkos-3.4.01-openmp}, reused while its stamp
#      matches. A Kokkos of your own wins: --kokkos PATH or Kokkos_ROOT=PATH in the environment.
#   3. kdem: `cmake --preset release` + `cmake --build --preset release` (build/).
#      --preset debug: a Debug build in build-debug/ against a second Kokkos built with bounds
#      checking (kokkos-3.4.01-openmp-debug in the same cache).
#      --cuda: the CUDA variant (needs nvcc): Kokkos 3.4.01 with CUDA + CUDA_LAMBDA +
#      ARCH_AMPERE80 (sm_80 code plus compute_80 PTX, so newer GPUs such as the H100 run it
#      through the JIT), patched for CUDA 13 by scripts/kokkos-3.4.01-cuda13.patch, in
#      kokkos-3.4.01-cuda-ampere80; kdem in build-cuda/ with g++ as the host compiler (Kokkos'
#      launch compiler sends the Kokkos translation units through nvcc_wrapper). Builds the
#      library and the `kdem` driver; KDEM_CUDA_TARGETS=all builds the tests too. Nothing here
#      runs on a GPU (perf/gpu_check.sh does, on a machine that has one). nvcc runs through
#      ccache when it is installed (cache in $KDEM_CACHE/ccache unless CCACHE_DIR is set;
#      scripts/lib/ccache-nvcc/nvcc): a rebuild of unchanged units costs ~1 CPU s each instead
#      of ~12. KDEM_CCACHE=0 turns that off, KDEM_CCACHE=1 makes a missing ccache an error.
#
# A failing step prints its name, the command, the end of its output, its log (under
# $KDEM_CACHE/logs/) and what to do, and the script exits 1.
#
# Environment: KDEM_CACHE (default ~/.cache/kdem), KDEM_KOKKOS_PREFIX, Kokkos_ROOT,
# KDEM_JOBS, KDEM_CCACHE, KDEM_DEBIAN_URI (archive URI when the machine's apt sources cannot
# tell it).
set -euo pipefail
shopt -s inherit_errexit  # a failing command inside $(...) fails the script too

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# shellcheck source=lib/debian-apt.sh
source "$ROOT/scripts/lib/debian-apt.sh"

CACHE=${KDEM_CACHE:-$HOME/.cache/kdem}
JOBS=${KDEM_JOBS:-$(nproc 2>/dev/null || echo 2)}
PRESET=release
DO_APT=1
DO_BUILD=1
USER_KOKKOS=${Kokkos_ROOT:-}

KOKKOS_VERSION=3.4.01
PYKOKKOS_VERSION=0.0.7
PYKOKKOS_SHA256=6339daced1e81a2748f381847d8717cd77d824407da3c263b9491b5630c642b0
KOKKOS_OPTIONS=(
  -DCMAKE_BUILD_TYPE=Release
  -DKokkos_ENABLE_SERIAL=ON
  -DKokkos_ENABLE_OPENMP=ON
  -DCMAKE_CXX_STANDARD=17
  -DBUILD_SHARED_LIBS=OFF
  -DCMAKE_POSITION_INDEPENDENT_CODE=ON
)
KOKKOS_FLAVOR=openmp

APT_PACKAGES=(
  build-essential cmake ninja-build pkg-config
  libopenmpi-dev openmpi-bin libhdf5-openmpi-dev
  libeigen3-dev libtomlplusplus-dev voro++-dev libmuparser-dev libvtk9-dev
  python3-matplotlib python3-h5py python3-venv python3-pip
  ccache doxygen
)
# Catch2 v3 lives in bookworm-backports (bookworm itself has 2.13).
BACKPORTS_PACKAGES=(catch2 libcatch2-dev)
APT_LOCK_TIMEOUT=600

log() { echo "[setup] $*"; }
die() { echo "[setup] error: $*" >&2; exit 1; }

# run_step STEP LOG ADVICE COMMAND...: runs COMMAND with its output in LOG (appended). On failure
# prints one block: the step, the command, its exit status, the last lines of its output, where
# the whole log is and what to do, then exits 1. Output of a step that passes stays in LOG.
run_step() {
  local step=$1 logfile=$2 advice=$3 rc=0
  shift 3
  mkdir -p "$(dirname "$logfile")"
  echo "+ $*" >> "$logfile"
  "$@" >> "$logfile" 2>&1 || rc=$?
  [[ $rc -ne 0 ]] || return 0
  {
    echo "[setup] error: step '$step' failed (exit $rc)"
    echo "[setup]   command: $*"
    echo "[setup]   last lines of its output:"
    tail -n 15 "$logfile" | sed 's/^/[setup]     | /'
    echo "[setup]   whole log: $logfile"
    echo "[setup]   what to do: $advice"
  } >&2
  exit 1
}

usage() {
  awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "${BASH_SOURCE[0]}"
  exit "${1:-0}"
}

while [[ $# -gt 0 ]]; do
  case "$1" in
    --kokkos) [[ $# -ge 2 ]] || die "--kokkos needs a path"; USER_KOKKOS=$2; shift 2 ;;
    --kokkos=*) USER_KOKKOS=${1#--kokkos=}; shift ;;
    --no-apt) DO_APT=0; shift ;;
    --no-build) DO_BUILD=0; shift ;;
    --jobs|-j) [[ $# -ge 2 ]] || die "$1 needs a number"; JOBS=$2; shift 2 ;;
    --preset) [[ $# -ge 2 ]] || die "--preset needs a name"; PRESET=$2; shift 2 ;;
    --cuda) PRESET=cuda; shift ;;
    -h|--help) usage 0 ;;
    *) echo "unknown option: $1" >&2; usage 2 ;;
  esac
done

# The debug preset gets a Kokkos of its own with bounds checking (an out-of-range View access
# aborts, naming the View) in a separate prefix.
if [[ "$PRESET" == debug ]]; then
  KOKKOS_FLAVOR=openmp-debug
  KOKKOS_OPTIONS=("${KOKKOS_OPTIONS[@]/-DCMAKE_BUILD_TYPE=Release/-DCMAKE_BUILD_TYPE=RelWithDebInfo}"
                  -DKokkos_ENABLE_DEBUG=ON -DKokkos_ENABLE_DEBUG_BOUNDS_CHECK=ON)
fi

KOKKOS_PATCH=""
if [[ "$PRESET" == cuda ]]; then
  command -v nvcc >/dev/null || [[ -x /usr/local/cuda/bin/nvcc ]] ||
    die "--cuda needs nvcc (the CUDA toolkit) on PATH or in /usr/local/cuda/bin"
  command -v nvcc >/dev/null || export PATH="/usr/local/cuda/bin:$PATH"
  KOKKOS_FLAVOR=cuda-ampere80
  KOKKOS_PATCH="$ROOT/scripts/kokkos-3.4.01-cuda13.patch"
  KOKKOS_OPTIONS=(
    -DCMAKE_BUILD_TYPE=Release
    -DKokkos_ENABLE_SERIAL=ON
    -DKokkos_ENABLE_CUDA=ON
    -DKokkos_ENABLE_CUDA_LAMBDA=ON
    -DKokkos_ARCH_AMPERE80=ON
    -DCMAKE_CXX_STANDARD=17
    -DBUILD_SHARED_LIBS=OFF
  )
fi

SECONDS=0

# ---------------------------------------------------------------------------------------------
# 1. Debian packages
# ---------------------------------------------------------------------------------------------
SUDO=()
if [[ $(id -u) -ne 0 ]]; then
  if command -v sudo >/dev/null; then SUDO=(sudo); fi
fi

pkg_installed() {
  [[ "$(dpkg-query -W -f='${db:Status-Status}' "$1" 2>/dev/null)" == installed ]]
}

catch2_v3_installed() {
  local v
  v=$(dpkg-query -W -f='${Version}' libcatch2-dev 2>/dev/null) || return 1
  pkg_installed libcatch2-dev && dpkg --compare-versions "$v" ge 3
}

apt_get() {
  log "+ apt-get $* (log: $CACHE/logs/apt.log)"
  run_step "apt: apt-get $1" "$CACHE/logs/apt.log" \
    "check the apt sources and the network (apt-get update by hand shows the reason); to install the packages yourself, see the list at the top of scripts/setup.sh and rerun with --no-apt" \
    "${SUDO[@]}" env DEBIAN_FRONTEND=noninteractive \
    apt-get -o DPkg::Lock::Timeout="$APT_LOCK_TIMEOUT" "$@"
}

# paraview's python3-paraview conflicts with python3-vtk9, which libvtk9-dev needs: with it
# installed (e.g. by `apt-get install liggghts` without --no-install-recommends, which pulls in
# paraview) apt would have to remove paraview to install libvtk9-dev, or it has already removed
# libvtk9-dev to install paraview. Stops with what to do instead of letting apt decide.
check_paraview_conflict() {
  pkg_installed python3-paraview || return 0
  pkg_installed libvtk9-dev && return 0
  die "python3-paraview is installed and conflicts with python3-vtk9, which libvtk9-dev (kdem's VTK output) needs.
[setup]   It usually comes from 'apt-get install lammps liggghts' without --no-install-recommends (liggghts recommends paraview).
[setup]   Either: apt-get remove python3-paraview paraview && scripts/setup.sh   (then install the peers with: apt-get install --no-install-recommends lammps liggghts)
[setup]   or:     keep paraview and build kdem without VTK output: scripts/setup.sh --no-apt after installing the other packages listed at the top of scripts/setup.sh by hand (CMake then turns VTK off)."
}

# Writes $KDEM_APT_ETC/sources.list.d/kdem-backports.sources unless an apt source already
# serves <codename>-backports. The URI is the one the machine uses for <codename> itself.
ensure_backports() {
  local codename suite found line uri signed file
  codename=$(kdem_debian_codename)
  suite="$codename-backports"
  if found=$(kdem_apt_find_suite "$suite"); then
    log "apt: $suite already enabled ($(cut -f3 <<<"$found"))"
    return 0
  fi
  line=$(kdem_debian_archive_uri) || die "cannot derive the $suite source"
  uri=$(cut -f1 <<<"$line")
  signed=$(cut -f2 <<<"$line")
  file="$KDEM_APT_ETC/sources.list.d/kdem-backports.sources"
  log "apt: enabling $suite from the machine's own Debian source: $uri -> $file"
  {
    echo "# Written by kdem scripts/setup.sh: $suite from the same archive as $codename."
    echo "Types: deb"
    echo "URIs: $uri"
    echo "Suites: $suite"
    echo "Components: main"
    if [[ -n "$signed" ]]; then echo "Signed-By: $signed"; fi
  } | "${SUDO[@]}" tee "$file" >/dev/null
}

step_apt() {
  local missing=() p
  for p in "${APT_PACKAGES[@]}"; do
    pkg_installed "$p" || missing+=("$p")
  done
  local need_catch2=0
  catch2_v3_installed || need_catch2=1
  if [[ ${#missing[@]} -eq 0 && $need_catch2 -eq 0 ]]; then
    log "apt: all ${#APT_PACKAGES[@]} packages and Catch2 v3 already installed, nothing to do"
    return 0
  fi
  command -v apt-get >/dev/null || die "apt-get not found: install the packages by hand: ${missing[*]} catch2 (v3)"
  if [[ ${#SUDO[@]} -eq 0 && $(id -u) -ne 0 ]]; then
    die "need root (or sudo) to install: ${missing[*]} ${BACKPORTS_PACKAGES[*]}"
  fi
  if [[ ${#missing[@]} -gt 0 ]]; then log "apt: missing: ${missing[*]}"; fi
  check_paraview_conflict
  if [[ $need_catch2 -eq 1 ]]; then
    log "apt: Catch2 v3 missing (from backports)"
    ensure_backports
  fi
  apt_get update
  if [[ ${#missing[@]} -gt 0 ]]; then
    apt_get install -y --no-install-recommends "${missing[@]}"
  fi
  if [[ $need_catch2 -eq 1 ]]; then
    local suite pkgs=()
    suite="$(kdem_debian_codename)-backports"
    for p in "${BACKPORTS_PACKAGES[@]}"; do pkgs+=("$p/$suite"); done
    apt_get install -y --no-install-recommends "${pkgs[@]}"
  fi
  catch2_v3_installed || die "Catch2 v3 is still not installed"
}

# ---------------------------------------------------------------------------------------------
# 2. Kokkos
# ---------------------------------------------------------------------------------------------
kokkos_stamp() {
  # What the prefix was built from: a change in any line triggers a rebuild.
  echo "kokkos=$KOKKOS_VERSION"
  echo "source=pykokkos-base-$PYKOKKOS_VERSION.tar.gz sha256=$PYKOKKOS_SHA256"
  echo "options=${KOKKOS_OPTIONS[*]}"
  echo "cxx=$(${CXX:-c++} -dumpfullversion -dumpversion 2>/dev/null | head -1)"
  if [[ -n "$KOKKOS_PATCH" ]]; then
    echo "patch=$(sha256sum "$KOKKOS_PATCH" | cut -d' ' -f1)"
    echo "nvcc=$(nvcc --version 2>/dev/null | tail -1)"
  fi
}

# The Python that makes the fetch venv: Debian's own python3 (python3-venv is installed by step
# 1), not whatever python3 comes first on PATH (pyenv, conda), whose venv module or version may
# differ from the one the pinned tools were chosen for.
fetch_python() {
  if [[ -x /usr/bin/python3 ]]; then echo /usr/bin/python3; else command -v python3; fi
}

# A venv holding exactly the hash-pinned tools of scripts/kokkos-fetch-requirements.txt; remade
# when that file or the Python changes (stamp .kdem-requirements in the venv).
ensure_fetch_venv() {
  local venv=$1 req="$ROOT/scripts/kokkos-fetch-requirements.txt" py stamp logfile="$CACHE/logs/fetch.log"
  py=$(fetch_python) || die "no python3 found (needed to fetch the Kokkos source with pip)"
  stamp="python=$("$py" -c 'import sys; print(sys.version.split()[0])') requirements=$(sha256sum "$req" | cut -d' ' -f1)"
  if [[ -x "$venv/bin/pip" && "$(cat "$venv/.kdem-requirements" 2>/dev/null)" == "$stamp" ]]; then
    return 0
  fi
  rm -rf "$venv"
  log "kokkos: creating a venv for pip in $venv ($py)" >&2
  run_step "kokkos: create the fetch venv" "$logfile" \
    "install python3-venv (apt-get install python3-venv), or run without --no-apt" \
    "$py" -m venv "$venv"
  log "kokkos: + pip install --require-hashes -r scripts/kokkos-fetch-requirements.txt (venv)" >&2
  run_step "kokkos: install the pinned fetch tools" "$logfile" \
    "check that PyPI is reachable (pip config, proxy); a hash mismatch means the registry served another file than the one pinned: do not edit the hash, report it" \
    "$venv/bin/pip" install --disable-pip-version-check --no-cache-dir --no-input --require-hashes \
    --no-deps --only-binary :all: -r "$req"
  echo "$stamp" > "$venv/.kdem-requirements"
}

fetch_kokkos_source() {
  # Prints the path of the verified sdist.
  local dl="$CACHE/downloads" venv="$CACHE/venv-fetch"
  local tarball="$dl/pykokkos-base-$PYKOKKOS_VERSION.tar.gz"
  mkdir -p "$dl"
  if [[ -f "$tarball" ]] && echo "$PYKOKKOS_SHA256  $tarball" | sha256sum -c --status; then
    log "kokkos: using cached $tarball (sha256 ok)" >&2
    echo "$tarball"
    return 0
  fi
  rm -f "$tarball"
  ensure_fetch_venv "$venv"
  log "kokkos: + pip download pykokkos-base==$PYKOKKOS_VERSION (sdist)" >&2
  # --no-build-isolation: the sdist's metadata is prepared with the venv's pinned tools, not
  # with whatever versions its pyproject.toml would let pip fetch.
  run_step "kokkos: download the pykokkos-base $PYKOKKOS_VERSION sdist" "$CACHE/logs/fetch.log" \
    "check that PyPI is reachable; or download pykokkos-base-$PYKOKKOS_VERSION.tar.gz yourself into $dl (it is sha256-checked), or pass --kokkos PATH to a Kokkos of your own" \
    "$venv/bin/pip" download --disable-pip-version-check --no-cache-dir --no-input --no-deps \
    --no-binary :all: --no-build-isolation "pykokkos-base==$PYKOKKOS_VERSION" -d "$dl"
  [[ -f "$tarball" ]] || die "pip did not produce $tarball (see $CACHE/logs/fetch.log)"
  if ! echo "$PYKOKKOS_SHA256  $tarball" | sha256sum -c --status; then
    local got
    got=$(sha256sum "$tarball" | cut -d' ' -f1)
    rm -f "$tarball"
    die "sha256 mismatch for pykokkos-base-$PYKOKKOS_VERSION.tar.gz: got $got, want $PYKOKKOS_SHA256 (the registry served another file: do not change the hash, report it)"
  fi
  log "kokkos: sha256 ok" >&2
  echo "$tarball"
}

build_kokkos() {
  local prefix=$1 tarball work src build stage
  tarball=$(fetch_kokkos_source)
  mkdir -p "$CACHE/tmp"
  work=$(mktemp -d "$CACHE/tmp/kokkos-build.XXXXXX")
  trap 'rm -rf "$work"' EXIT
  log "kokkos: unpacking external/kokkos from the sdist"
  tar -xzf "$tarball" -C "$work" "pykokkos-base-$PYKOKKOS_VERSION/external/kokkos"
  src="$work/pykokkos-base-$PYKOKKOS_VERSION/external/kokkos"
  [[ -f "$src/CMakeLists.txt" ]] || die "no external/kokkos in the sdist"
  build="$work/build"
  stage="$work/stage"
  local extra=()
  if [[ -n "$KOKKOS_PATCH" ]]; then
    log "kokkos: applying $(basename "$KOKKOS_PATCH") (CUDA 13 fixes)"
    patch -d "$src" -p1 --quiet < "$KOKKOS_PATCH" || die "the Kokkos patch does not apply"
    extra=(-DCMAKE_CXX_COMPILER="$src/bin/nvcc_wrapper")
  fi
  local klog="$CACHE/logs/kokkos-$KOKKOS_FLAVOR.log"
  : > "$klog"
  log "kokkos: configuring ${KOKKOS_OPTIONS[*]} (log: $klog)"
  run_step "kokkos: configure" "$klog" \
    "check that cmake, ninja and a C++17 compiler are installed (run without --no-apt)" \
    cmake -S "$src" -B "$build" -G Ninja "${KOKKOS_OPTIONS[@]}" "${extra[@]}" \
    -DCMAKE_INSTALL_PREFIX="$prefix"
  log "kokkos: building with $JOBS jobs"
  run_step "kokkos: build" "$klog" \
    "a compiler error here is a toolchain problem (see the log); if the machine ran out of memory, rerun with --jobs 1" \
    cmake --build "$build" -j "$JOBS"
  # Install into a staging copy, then swap it in, so that a build that is using the old prefix
  # never sees a half-written one.
  run_step "kokkos: install" "$klog" "check the free space under $CACHE" \
    env DESTDIR="$stage" cmake --install "$build"
  mkdir -p "$(dirname "$prefix")"
  if [[ -d "$prefix" ]] && diff -rq --exclude=.kdem-stamp "$stage$prefix" "$prefix" >/dev/null 2>&1; then
    # Byte-identical to what is there (e.g. an unstamped prefix built by hand the same way):
    # keep those files, so that builds using them do not see new timestamps and recompile.
    log "kokkos: $prefix already holds exactly this build; stamping it"
    kokkos_stamp > "$prefix/.kdem-stamp"
    rm -rf "$work"
    trap - EXIT
    return 0
  fi
  kokkos_stamp > "$stage$prefix/.kdem-stamp"
  if [[ -e "$prefix" ]]; then
    mv "$prefix" "$work/old-prefix"
  fi
  mv "$stage$prefix" "$prefix"
  rm -rf "$work"
  trap - EXIT
  log "kokkos: installed into $prefix"
}

step_kokkos() {
  if [[ -n "$USER_KOKKOS" ]]; then
    [[ -d "$USER_KOKKOS" ]] || die "Kokkos path $USER_KOKKOS does not exist"
    USER_KOKKOS=$(cd "$USER_KOKKOS" && pwd)
    if ! find "$USER_KOKKOS" -maxdepth 5 -name KokkosConfig.cmake 2>/dev/null | grep -q .; then
      die "no KokkosConfig.cmake under $USER_KOKKOS (give the Kokkos install prefix)"
    fi
    KOKKOS_PREFIX=$USER_KOKKOS
    log "kokkos: using your Kokkos at $KOKKOS_PREFIX (not building one)"
    return 0
  fi
  KOKKOS_PREFIX=${KDEM_KOKKOS_PREFIX:-$CACHE/kokkos-$KOKKOS_VERSION-$KOKKOS_FLAVOR}
  if [[ -f "$KOKKOS_PREFIX/.kdem-stamp" ]] && [[ "$(cat "$KOKKOS_PREFIX/.kdem-stamp")" == "$(kokkos_stamp)" ]]; then
    log "kokkos: $KOKKOS_PREFIX is up to date (stamp matches), reusing it"
    return 0
  fi
  if [[ -e "$KOKKOS_PREFIX" ]]; then
    log "kokkos: $KOKKOS_PREFIX has no matching stamp, rebuilding it"
  else
    log "kokkos: building Kokkos $KOKKOS_VERSION into $KOKKOS_PREFIX"
  fi
  local t0=$SECONDS
  build_kokkos "$KOKKOS_PREFIX"
  log "kokkos: done in $((SECONDS - t0)) s"
}

# ---------------------------------------------------------------------------------------------
# 3. kdem
# ---------------------------------------------------------------------------------------------
cache_value() {  # cache_value BUILD_DIR VAR
  sed -n "s/^$2:[A-Z]*=//p" "$1/CMakeCache.txt" 2>/dev/null | head -1
}

# nvcc through ccache for the CUDA build (KDEM_CCACHE: auto = when installed, 0 = never, 1 =
# required). Kokkos' nvcc_wrapper runs the first nvcc on PATH: scripts/lib/ccache-nvcc/nvcc,
# which hands the real one (KDEM_REAL_NVCC) to ccache. Only nvcc units: the plain g++ units of
# a CUDA build are few, and a compiler launcher would get in the way of Kokkos' own.
use_ccache_for_nvcc() {
  local mode=${KDEM_CCACHE:-auto} real
  [[ "$mode" != 0 ]] || { log "kdem: ccache off (KDEM_CCACHE=0)"; return 0; }
  if ! command -v ccache >/dev/null; then
    [[ "$mode" != 1 ]] || die "KDEM_CCACHE=1 but ccache is not installed"
    log "kdem: ccache not installed: nvcc runs without a cache"
    return 0
  fi
  real=$(command -v nvcc)
  [[ "$real" != "$ROOT/scripts/lib/ccache-nvcc/nvcc" ]] || return 0  # already set up
  export KDEM_REAL_NVCC=$real
  export CCACHE_DIR=${CCACHE_DIR:-$CACHE/ccache}
  # Paths under the checkout are hashed relative to it, so a fresh clone elsewhere (CI) reuses
  # the objects of an earlier clone of the same sources.
  export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$ROOT}
  export PATH="$ROOT/scripts/lib/ccache-nvcc:$PATH"
  ccache --zero-stats >/dev/null 2>&1 || true
  log "kdem: nvcc through ccache (cache $CCACHE_DIR, real nvcc $real; KDEM_CCACHE=0 turns it off)"
  CCACHE_REPORT=1
}

step_build() {
  # Preset "release" builds in build/, every other preset NAME in build-NAME/ (CMakePresets.json).
  local bdir="$ROOT/build"
  [[ "$PRESET" == release ]] || bdir="$ROOT/build-$PRESET"
  # A build dir made by hand with another generator or another Kokkos cannot be reused as is.
  if [[ -f "$bdir/CMakeCache.txt" ]]; then
    local gen kroot
    gen=$(cache_value "$bdir" CMAKE_GENERATOR)
    kroot=$(cache_value "$bdir" Kokkos_ROOT)
    if [[ "$gen" != Ninja || "$kroot" != "$KOKKOS_PREFIX" ]]; then
      log "kdem: $bdir was configured with generator '$gen' and Kokkos '$kroot': reconfiguring from scratch"
      rm -rf "$bdir/CMakeCache.txt" "$bdir/CMakeFiles"
    fi
  fi
  log "kdem: + Kokkos_ROOT=$KOKKOS_PREFIX cmake --preset $PRESET"
  (cd "$ROOT" && Kokkos_ROOT="$KOKKOS_PREFIX" cmake --preset "$PRESET") ||
    die "step 'kdem: configure' failed: Kokkos_ROOT=$KOKKOS_PREFIX cmake --preset $PRESET (CMake's message above names what is missing; rerun without --no-apt to install the packages, or remove ${bdir#"$ROOT"/}/ and rerun)"
  if [[ "$PRESET" == cuda ]]; then use_ccache_for_nvcc; fi
  log "kdem: + cmake --build --preset $PRESET -j $JOBS"
  if [[ "$PRESET" == cuda && "${KDEM_CUDA_TARGETS:-}" != all ]]; then
    (cd "$ROOT" && cmake --build --preset "$PRESET" -j "$JOBS" --target kdem) ||
      die "step 'kdem: CUDA build' failed: cmake --build --preset $PRESET --target kdem (the first compiler error above is the cause)"
  else
    (cd "$ROOT" && cmake --build --preset "$PRESET" -j "$JOBS") ||
      die "step 'kdem: build' failed: cmake --build --preset $PRESET -j $JOBS (the first compiler error above is the cause; out of memory: rerun with --jobs 1)"
  fi
  if [[ -x "$bdir/drivers/kdem" ]]; then
    log "kdem: built ${bdir#"$ROOT"/}/drivers/kdem"
  fi
  if [[ "${CCACHE_REPORT:-0}" == 1 ]]; then
    log "kdem: ccache: $(ccache --print-stats 2>/dev/null | awk -F'\t' '$1 ~ /^(direct_cache_hit|preprocessed_cache_hit|cache_miss)$/ {printf "%s %s  ", $1, $2}')"
  fi
}

if [[ $DO_APT -eq 1 ]]; then step_apt; else log "apt: skipped (--no-apt)"; fi
step_kokkos
if [[ $DO_BUILD -eq 1 ]]; then step_build; else log "kdem: build skipped (--no-build)"; fi
log "done in ${SECONDS} s"
