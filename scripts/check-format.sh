#!/usr/bin/env bash
# Checks the C++ sources against .clang-format (clang-format 14) without changing them.
#
#   scripts/check-format.sh            the C++ files changed against the merge base with main
#                                      (committed, staged and unstaged), as a pull request sees them
#   scripts/check-format.sh --base REV the files changed against REV instead
#   scripts/check-format.sh --all      every tracked C++ file
#   scripts/check-format.sh --fix ...  rewrite the selected files in place instead of checking
#
# Exit 0: every selected file is formatted; 1: some are not (each named, with the number of lines
# clang-format would change); 2: usage error or no clang-format. CLANG_FORMAT overrides the binary.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

mode=changed base=main fix=0
while [[ $# -gt 0 ]]; do
  case $1 in
    --all) mode=all ;;
    --base) base=${2:?--base needs a revision}; shift ;;
    --fix) fix=1 ;;
    -h|--help) sed -n '2,12p' "$0"; exit 0 ;;
    *) echo "check-format.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done

cf=${CLANG_FORMAT:-}
if [[ -z $cf ]]; then
  for c in clang-format-14 clang-format; do
    if command -v "$c" >/dev/null; then cf=$c; break; fi
  done
fi
if [[ -z $cf ]]; then echo "check-format.sh: clang-format (14) not found" >&2; exit 2; fi

pattern='\.(cpp|hpp|h|cc)$'
exclude='^(build[^/]*|scripts/kokkos|tests/stability/fuzz_regressions)/'
if [[ $mode == all ]]; then
  mapfile -t files < <(git ls-files | grep -E "$pattern" | grep -vE "$exclude" || true)
else
  mb=$(git merge-base HEAD "$base" 2>/dev/null) || { echo "check-format.sh: no merge base with $base" >&2; exit 2; }
  mapfile -t files < <({ git diff --name-only --diff-filter=ACMR "$mb"; git ls-files --others --exclude-standard; } |
                       sort -u | grep -E "$pattern" | grep -vE "$exclude" || true)
fi
[[ ${#files[@]} -gt 0 ]] || { echo "check-format.sh: no C++ file to check"; exit 0; }

if [[ $fix == 1 ]]; then
  "$cf" -i --style=file "${files[@]}"
  echo "check-format.sh: formatted ${#files[@]} files"
  exit 0
fi

bad=0 lines=0
for f in "${files[@]}"; do
  n=$("$cf" --style=file "$f" | diff "$f" - | grep -c '^[<>]' || true)
  if [[ $n -gt 0 ]]; then
    echo "$f: $n lines differ from .clang-format"
    bad=$((bad + 1)) lines=$((lines + n))
  fi
done
if [[ $bad -gt 0 ]]; then
  echo "check-format.sh: $bad of ${#files[@]} files not formatted ($lines lines); scripts/check-format.sh --fix formats them"
  exit 1
fi
echo "check-format.sh: ${#files[@]} files formatted"
