#!/usr/bin/env bash
# Checks that every kdem library translation unit compiles against Kokkos 5 (C++20), without
# installing Kokkos 5: Debian sid's libkokkos-dev is fetched with `apt-get download` through a
# private apt configuration (own sources file, lists and cache under ~/.cache/kdem/kokkos5; the
# machine's apt state is neither read for sources nor changed), unpacked with `dpkg -x` into a
# temporary folder, and each TU is run through `g++ -std=c++20 -fopenmp -fsyntax-only`.
#
#   scripts/check-kokkos5.sh [--build-dir DIR] [--jobs N] [--headers] [--werror-deprecated]
#                            [--refresh]
#
# TUs and their flags (include dirs, defines, the generated core/kdem_config.hpp) come from
# DIR/compile_commands.json (default build/, written by the CMake presets), with the Kokkos 3
# include dirs swapped for Kokkos 5's. Without a build, core|contact|boundary|io/*.cpp are
# checked with -I<repo root> and a generated kdem_config.hpp (all optional features on).
# --headers also compiles every public header (core|contact|boundary|io/*.hpp) on its own.
# Exit status: 0 when every TU compiles, 1 otherwise. Deprecation warnings are listed and
# counted; --werror-deprecated makes them failures.
#
# Environment: KDEM_CACHE (default ~/.cache/kdem), KDEM_DEBIAN_URI (archive URI override),
# KDEM_KOKKOS5_PACKAGE (default libkokkos-dev), CXX (default g++).
set -euo pipefail
shopt -s inherit_errexit  # a failing command inside $(...) fails the script too

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# shellcheck source=lib/debian-apt.sh
source "$ROOT/scripts/lib/debian-apt.sh"

BUILD_DIR="$ROOT/build"
JOBS=${KDEM_JOBS:-$(nproc 2>/dev/null || echo 2)}
WERROR_DEPRECATED=0
REFRESH=0
HEADERS=0
PACKAGE=${KDEM_KOKKOS5_PACKAGE:-libkokkos-dev}
CXX_BIN=${CXX:-g++}
CACHE=${KDEM_CACHE:-$HOME/.cache/kdem}/kokkos5
LIBRARY_FOLDERS=(core contact boundary io)

log() { echo "[kokkos5] $*"; }
die() { echo "[kokkos5] error: $*" >&2; exit 1; }

while [[ $# -gt 0 ]]; do
  case "$1" in
    --build-dir) BUILD_DIR=$(cd "$2" && pwd); shift 2 ;;
    --jobs|-j) JOBS=$2; shift 2 ;;
    --werror-deprecated) WERROR_DEPRECATED=1; shift ;;
    --refresh) REFRESH=1; shift ;;
    --headers) HEADERS=1; shift ;;
    -h|--help) awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "${BASH_SOURCE[0]}"; exit 0 ;;
    *) die "unknown option $1 (see --help)" ;;
  esac
done

SECONDS=0
command -v apt-get >/dev/null || die "apt-get is needed (Debian/Ubuntu)"
command -v dpkg >/dev/null || die "dpkg is needed"
command -v "$CXX_BIN" >/dev/null || die "$CXX_BIN not found"

# ---- 1. private apt configuration for sid ------------------------------------------------------
APT_DIR="$CACHE/apt"
mkdir -p "$APT_DIR/lists/partial" "$APT_DIR/cache/archives/partial" "$CACHE/debs"
line=$(kdem_debian_archive_uri) || die "cannot derive the Debian archive URI from the apt sources"
URI=$(cut -f1 <<<"$line")
SIGNED=$(cut -f2 <<<"$line")
{
  echo "# Written by kdem scripts/check-kokkos5.sh (private; not used by the system's apt)."
  echo "Types: deb"
  echo "URIs: $URI"
  echo "Suites: sid"
  echo "Components: main"
  if [[ -n "$SIGNED" ]]; then echo "Signed-By: $SIGNED"; fi
} > "$APT_DIR/sid.sources.new"
if ! cmp -s "$APT_DIR/sid.sources.new" "$APT_DIR/sid.sources" 2>/dev/null; then
  mv "$APT_DIR/sid.sources.new" "$APT_DIR/sid.sources"
  REFRESH=1
else
  rm -f "$APT_DIR/sid.sources.new"
fi
APT_OPTS=(
  -o Dir::Etc::SourceList="$APT_DIR/sid.sources"
  -o Dir::Etc::SourceParts=/dev/null
  -o Dir::Etc::Preferences=/dev/null
  -o Dir::Etc::PreferencesParts=/dev/null
  -o Dir::State::Lists="$APT_DIR/lists"
  -o Dir::Cache="$APT_DIR/cache"
  -o APT::Get::List-Cleanup=0
)
if [[ $(id -u) -eq 0 ]]; then
  # Downloads land in ~/.cache (not readable by the _apt user); say so instead of warning.
  APT_OPTS+=(-o APT::Sandbox::User=root)
fi

# The package index is refreshed once a day (or with --refresh); a cached .deb of a version 5
# is still used when the refresh fails (offline).
lists_fresh=0
if [[ $REFRESH -eq 0 ]] && compgen -G "$APT_DIR/lists/*_Packages*" >/dev/null &&
   [[ -z $(find "$APT_DIR/lists" -maxdepth 1 -name '*_Packages*' -mmin +1440 -print -quit) ]]; then
  lists_fresh=1
fi
if [[ $lists_fresh -eq 0 ]]; then
  log "+ apt-get update (private sid list from $URI)"
  if ! apt-get "${APT_OPTS[@]}" -q update > "$APT_DIR/update.log" 2>&1; then
    cat "$APT_DIR/update.log" >&2
    log "warning: apt-get update failed; trying the cached package"
  fi
else
  log "sid package index is less than a day old, not refreshing (--refresh forces it)"
fi

VERSION=$(apt-cache "${APT_OPTS[@]}" policy "$PACKAGE" 2>/dev/null | sed -n "s/^ *Candidate: *//p" || true)
if [[ -z "$VERSION" || "$VERSION" == "(none)" ]]; then
  VERSION=""
fi
DEB=""
if [[ -n "$VERSION" ]]; then
  [[ "${VERSION%%.*}" =~ ^([0-9]+:)?5$ ]] || die "sid's $PACKAGE is $VERSION, not Kokkos 5"
  for f in "$CACHE/debs/${PACKAGE}_${VERSION/*:/}_"*.deb; do [[ -f "$f" ]] && DEB=$f; done
  if [[ -z "$DEB" ]]; then
    log "+ apt-get download $PACKAGE=$VERSION"
    (cd "$CACHE/debs" && apt-get "${APT_OPTS[@]}" -q download "$PACKAGE=$VERSION")
    for f in "$CACHE/debs/${PACKAGE}_${VERSION/*:/}_"*.deb; do [[ -f "$f" ]] && DEB=$f; done
  else
    log "using cached $(basename "$DEB")"
  fi
else
  DEB=$(ls -t "$CACHE/debs/${PACKAGE}_5."*.deb 2>/dev/null | head -1 || true)
  if [[ -n "$DEB" ]]; then log "warning: no $PACKAGE in the sid index; using cached $(basename "$DEB")"; fi
fi
[[ -n "$DEB" && -f "$DEB" ]] || die "could not fetch $PACKAGE from sid"

# ---- 2. unpack (never installed) --------------------------------------------------------------
TMP=$(mktemp -d "${TMPDIR:-/tmp}/kdem-kokkos5.XXXXXX")
trap 'rm -rf "$TMP"' EXIT
dpkg -x "$DEB" "$TMP/root"
CORE_HPP=$(find "$TMP/root" -name Kokkos_Core.hpp -print -quit)
[[ -n "$CORE_HPP" ]] || die "no Kokkos_Core.hpp in $(basename "$DEB")"
K5_INCLUDE=$(dirname "$CORE_HPP")
K5_FLAGS=(-isystem "$K5_INCLUDE")
CONFIG_H=$(find "$TMP/root" -name KokkosCore_config.h -print -quit)
if [[ -z "$CONFIG_H" ]]; then
  # Some packagings keep the configured header in an arch-specific folder of another package:
  # write the configuration this check needs (OpenMP host backend, C++20).
  mkdir -p "$TMP/config"
  ver=${VERSION:-$(basename "$DEB" | sed 's/^[^_]*_\([0-9.]*\).*/\1/')}
  IFS=. read -r vmaj vmin vpat <<<"${ver%%[-+~]*}"
  cat > "$TMP/config/KokkosCore_config.h" <<EOF
#if !defined(KOKKOS_MACROS_HPP) || defined(KOKKOS_CORE_CONFIG_H)
#error "Do not include KokkosCore_config.h directly; include Kokkos_Macros.hpp instead."
#else
#define KOKKOS_CORE_CONFIG_H
#endif
#define KOKKOS_VERSION $((vmaj * 10000 + vmin * 100 + vpat))
#define KOKKOS_VERSION_MAJOR $vmaj
#define KOKKOS_VERSION_MINOR $vmin
#define KOKKOS_VERSION_PATCH $vpat
#define KOKKOS_ENABLE_SERIAL
#define KOKKOS_ENABLE_OPENMP
#define KOKKOS_ENABLE_CXX20
#define KOKKOS_ENABLE_IMPL_MDSPAN
#define KOKKOS_ENABLE_LIBDL
EOF
  K5_FLAGS=(-isystem "$TMP/config" "${K5_FLAGS[@]}")
  log "generated KokkosCore_config.h (none in the package)"
elif [[ "$(dirname "$CONFIG_H")" != "$K5_INCLUDE" ]]; then
  K5_FLAGS+=(-isystem "$(dirname "$CONFIG_H")")
fi
K5_VERSION=$(sed -n 's/^#define KOKKOS_VERSION \([0-9]*\).*/\1/p' "${CONFIG_H:-$TMP/config/KokkosCore_config.h}")
log "Kokkos $K5_VERSION headers from $(basename "$DEB") in $K5_INCLUDE"

# ---- 3. the translation units and their flags ---------------------------------------------------
# One line per TU: the source path, then its flags, NUL-separated, in $TMP/tus.
if [[ -f "$BUILD_DIR/compile_commands.json" ]]; then
  log "TUs and flags from ${BUILD_DIR#"$ROOT"/}/compile_commands.json (CMake source lists)"
  python3 - "$BUILD_DIR/compile_commands.json" "$ROOT" "${LIBRARY_FOLDERS[@]}" > "$TMP/tus" <<'PY'
import json, os, shlex, sys
db, root, folders = sys.argv[1], os.path.realpath(sys.argv[2]), sys.argv[3:]
seen = set()
for e in json.load(open(db)):
    src = os.path.realpath(os.path.join(e.get("directory", ""), e["file"]))
    rel = os.path.relpath(src, root)
    if rel.split(os.sep)[0] not in folders or not rel.endswith(".cpp") or rel in seen:
        continue
    seen.add(rel)
    args = e["arguments"] if "arguments" in e else shlex.split(e["command"])
    keep, i = [], 1
    while i < len(args):
        a = args[i]
        if a in ("-I", "-isystem", "-iquote", "-D", "-U", "-include") and i + 1 < len(args):
            opt, val = a, args[i + 1]
            i += 2
        elif a[:2] in ("-I", "-D", "-U") and len(a) > 2:
            opt, val = a[:2], a[2:]
            i += 1
        elif a.startswith("-isystem") or a.startswith("-iquote"):
            opt = "-isystem" if a.startswith("-isystem") else "-iquote"
            val = a[len(opt):]
            i += 1
        else:
            i += 1
            continue
        if opt in ("-I", "-isystem", "-iquote"):
            d = os.path.join(e.get("directory", ""), val)
            # Drop the Kokkos 3 headers; Kokkos 5's take their place.
            if os.path.exists(os.path.join(d, "KokkosCore_config.h")):
                continue
            val = d
        keep += [opt, val]
    sys.stdout.write("\0".join([src] + keep) + "\n")
PY
else
  log "no ${BUILD_DIR#"$ROOT"/}/compile_commands.json: checking core|contact|boundary|io/*.cpp with defaults"
  mkdir -p "$TMP/gen/core"
  sed -e 's/@PROJECT_VERSION@/0.0.0/; s/@PROJECT_VERSION_[A-Z]*@/0/; s/@KDEM_GIT_HASH@/unknown/' \
      -e 's/@Kokkos_VERSION@/5/' -e 's/^#cmakedefine01 \(.*\)$/#define \1 1/' \
      "$ROOT/cmake/kdem_config.hpp.in" > "$TMP/gen/core/kdem_config.hpp"
  extra=(-I "$ROOT" -I "$TMP/gen")
  for d in /usr/lib/x86_64-linux-gnu/openmpi/include /usr/include/hdf5/openmpi /usr/include/vtk-9.1; do
    [[ -d "$d" ]] && extra+=(-isystem "$d")
  done
  : > "$TMP/tus"
  for folder in "${LIBRARY_FOLDERS[@]}"; do
    for f in "$ROOT/$folder"/*.cpp; do
      [[ -f "$f" ]] && (IFS=$'\0'; printf '%s' "$f"; printf '\0%s' "${extra[@]}"; echo) >> "$TMP/tus"
    done
  done
fi
[[ -s "$TMP/tus" ]] || die "no library translation units found"
N_TUS=$(wc -l < "$TMP/tus")

if [[ $HEADERS -eq 1 ]]; then
  # Every public header on its own (and twice, for the include guard), with the union of the
  # library TUs' flags: a header that only compiles after some other include fails here.
  python3 - "$TMP/tus" "$TMP/headers" "$ROOT" "${LIBRARY_FOLDERS[@]}" >> "$TMP/tus" <<'PY'
import os, sys
tus, out, root, folders = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4:]
flags, seen = [], set()
for line in open(tus, "rb"):
    f = line.rstrip(b"\n").split(b"\0")[1:]
    for opt, val in zip(f[0::2], f[1::2]):
        if (opt, val) not in seen:
            seen.add((opt, val)); flags += [opt, val]
os.makedirs(out, exist_ok=True)
for folder in folders:
    d = os.path.join(root, folder)
    for h in sorted(os.listdir(d)) if os.path.isdir(d) else []:
        if not h.endswith(".hpp"):
            continue
        inc = f"{folder}/{h}"
        src = os.path.join(out, inc.replace("/", "__") + ".cpp")
        with open(src, "w") as w:
            w.write(f'// header check: {inc}\n#include "{inc}"\n#include "{inc}"\n')
        sys.stdout.buffer.write(b"\0".join([src.encode()] + flags) + b"\n")
PY
  log "also checking $(($(wc -l < "$TMP/tus") - N_TUS)) public headers on their own (--headers)"
fi
N=$(wc -l < "$TMP/tus")

# ---- 4. compile ------------------------------------------------------------------------------
log "g++ -std=c++20 -fopenmp -fsyntax-only on $N TUs ($JOBS at a time)"
mkdir -p "$TMP/out"
check_one() {  # check_one INDEX  (reads line INDEX of $TMP/tus)
  local idx=$1 src flags=()
  mapfile -d '' -t flags < <(sed -n "${idx}p" "$TMP/tus" | tr -d '\n')
  src=${flags[0]}
  flags=("${flags[@]:1}")
  if "$CXX_BIN" -std=c++20 -fopenmp -fsyntax-only -Wall -Wextra "${K5_FLAGS[@]}" "${flags[@]}" \
       "$src" > "$TMP/out/$idx.log" 2>&1; then
    echo "ok $src" > "$TMP/out/$idx.status"
  else
    echo "FAIL $src" > "$TMP/out/$idx.status"
  fi
}
export -f check_one
export TMP CXX_BIN
export K5_FLAGS_STR
K5_FLAGS_STR=$(printf '%s\n' "${K5_FLAGS[@]}")
# Arrays cannot be exported: rebuild K5_FLAGS inside each worker.
seq 1 "$N" | xargs -P "$JOBS" -I{} bash -c 'mapfile -t K5_FLAGS <<<"$K5_FLAGS_STR"; check_one {}'

fail=0 deprecated=0
for idx in $(seq 1 "$N"); do
  read -r status src < "$TMP/out/$idx.status"
  rel=${src#"$ROOT"/}
  if [[ "$src" == "$TMP/headers/"* ]]; then rel="header $(sed -n 's|^// header check: ||p' "$src")"; fi
  d=$(grep -c 'Wdeprecated-declarations\|is deprecated' "$TMP/out/$idx.log" || true)
  w=$(grep -c 'warning:' "$TMP/out/$idx.log" || true)
  if [[ "$status" == ok ]]; then
    if [[ $w -gt 0 ]]; then
      echo "  ok    $rel ($w warnings, $d about deprecated Kokkos API)"
      sed 's/^/        /' "$TMP/out/$idx.log" | grep -A3 'warning:' | head -20
    else
      echo "  ok    $rel"
    fi
  else
    echo "  FAIL  $rel"
    sed 's/^/        /' "$TMP/out/$idx.log" | grep -v '^ *$' | head -40
    fail=$((fail + 1))
  fi
  deprecated=$((deprecated + d))
done
if [[ $WERROR_DEPRECATED -eq 1 && $deprecated -gt 0 ]]; then
  log "$deprecated deprecation warnings (--werror-deprecated)"
  fail=$((fail + 1))
fi
log "$((N - fail)) of $N files compile against Kokkos $K5_VERSION (C++20); $deprecated deprecation warnings; ${SECONDS} s"
if [[ $fail -gt 0 ]]; then
  log "FAILED: $fail TU(s) do not compile against Kokkos 5"
  exit 1
fi
