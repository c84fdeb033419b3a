# Helpers shared by scripts/setup.sh and scripts/check-kokkos5.sh (sourced, not run).
#
# They read the machine's own apt sources (deb822 *.sources files and one-line *.list files) so
# that every archive address kdem uses is derived from what the machine already trusts: no host
# name is ever written into the repository. KDEM_APT_ETC overrides /etc/apt (for testing the
# parsers on a copy).

KDEM_APT_ETC=${KDEM_APT_ETC:-/etc/apt}

# Prints the apt source files, main list first.
kdem_apt_source_files() {
  local f
  [[ -f "$KDEM_APT_ETC/sources.list" ]] && echo "$KDEM_APT_ETC/sources.list"
  for f in "$KDEM_APT_ETC"/sources.list.d/*.list "$KDEM_APT_ETC"/sources.list.d/*.sources; do
    [[ -f "$f" ]] && echo "$f"
  done
  return 0
}

# kdem_apt_find_suite SUITE: for the first enabled "deb" entry that serves SUITE, prints
# "URI<TAB>SIGNED_BY<TAB>FILE" (SIGNED_BY empty when the entry names no key file). Exit 1 if none.
kdem_apt_find_suite() {
  local want=$1 f out
  while IFS= read -r f; do
    if [[ "$f" == *.sources ]]; then
      # deb822: one stanza per paragraph. Only single-line fields are needed here; an inline
      # (multi-line) Signed-By key is not copied (the keyring in trusted.gpg.d then applies).
      out=$(awk -v want="$want" -v file="$f" '
        BEGIN { RS = ""; FS = "\n" }
        {
          types = ""; uris = ""; suites = ""; signed = ""; enabled = "yes"
          for (i = 1; i <= NF; i++) {
            line = $i
            if (line ~ /^[ \t]*#/ || line ~ /^[ \t]/) continue
            if (match(line, /^[A-Za-z-]+:/)) {
              key = tolower(substr(line, 1, RLENGTH - 1))
              val = substr(line, RLENGTH + 1)
              gsub(/^[ \t]+|[ \t]+$/, "", val)
              if (key == "types") types = val
              else if (key == "uris") uris = val
              else if (key == "suites") suites = val
              else if (key == "signed-by" && val ~ /^\//) signed = val
              else if (key == "enabled") enabled = tolower(val)
            }
          }
          if (enabled == "no" || types !~ /(^|[ \t])deb([ \t]|$)/) next
          n = split(suites, s, /[ \t]+/)
          for (j = 1; j <= n; j++) if (s[j] == want) {
            split(uris, u, /[ \t]+/)
            print u[1] "\t" signed "\t" file
            exit
          }
        }' "$f")
    else
      # One-line format: deb [opt=val ...] URI SUITE COMPONENTS...
      out=$(awk -v want="$want" -v file="$f" '
        $1 == "deb" {
          i = 2; signed = ""
          if ($2 ~ /^\[/) {
            for (; i <= NF; i++) {
              if ($i ~ /signed-by=/) { v = $i; sub(/.*signed-by=/, "", v); sub(/\]$/, "", v); signed = v }
              if ($i ~ /\]$/) { i++; break }
            }
          }
          if ($(i + 1) == want) { print $i "\t" signed "\t" file; exit }
        }' "$f")
    fi
    if [[ -n "$out" ]]; then
      echo "$out"
      return 0
    fi
  done < <(kdem_apt_source_files)
  return 1
}

# The machine's Debian release codename (bookworm on Debian 12).
kdem_debian_codename() {
  local codename=""
  if [[ -r /etc/os-release ]]; then
    codename=$(. /etc/os-release && echo "${VERSION_CODENAME:-}")
  fi
  echo "${codename:-bookworm}"
}

# kdem_debian_archive_uri: the URI the machine uses for its own release (e.g. bookworm), which is
# the Debian archive that also serves -backports and sid. KDEM_DEBIAN_URI overrides it.
# Prints "URI<TAB>SIGNED_BY".
kdem_debian_archive_uri() {
  if [[ -n "${KDEM_DEBIAN_URI:-}" ]]; then
    printf '%s\t%s\n' "$KDEM_DEBIAN_URI" ""
    return 0
  fi
  local codename line
  codename=$(kdem_debian_codename)
  line=$(kdem_apt_find_suite "$codename") || {
    echo "error: no apt source for suite '$codename' found under $KDEM_APT_ETC" >&2
    echo "       (set KDEM_DEBIAN_URI to the Debian archive URI to use)" >&2
    return 1
  }
  printf '%s\t%s\n' "$(cut -f1 <<<"$line")" "$(cut -f2 <<<"$line")"
}
