#!/bin/bash
# kdem vs LAMMPS vs LIGGGHTS on the shared peer scenes (../shared/peers), in ONE run:
# scenes dense and settle, 32,768 and 262,144 grains, 1 and 2 cores, Hooke and Hertz-Mindlin for
# kdem, both LAMMPS newton settings, cases interleaved and repeated. Prints a JSON document (every
# sample, medians, ratios kdem/LAMMPS and kdem/LIGGGHTS) and a markdown table; --out keeps the JSON.
#
# usage: perf/compare_peers.sh [--build DIR] [--repeat R] [--warm W] [--steps S] [--out FILE.json]
#                              [any other perf/compare_lammps.sh option, e.g. --sizes 32768]
# Defaults: --repeat 3 --warm 100 --steps 500 (the same steps for every code and case).
# This is perf/compare_lammps.sh with the full matrix as defaults (later options override them);
# see it for the environment (KDEM_PEERS, KDEM_PEER_DATA) and the packages it needs.
# Expected duration on an idle 2-core machine: ~11 minutes per repetition (~35 min for --repeat 3),
# most of it the 262,144-grain cases. Run it on an otherwise idle machine.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
exec "$here/compare_lammps.sh" --scenes "dense settle" --sizes "32768 262144" --threads "1 2" \
  --laws "hooke hertz-mindlin" --newton both --repeat 3 --warm 100 --steps 500 "$@"
