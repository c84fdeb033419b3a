#!/bin/bash
# kdem against LAMMPS (and LIGGGHTS) on the "dense" (and "settle") scenes of ../shared/peers, same
# grains, same cores, in ONE run: kdem at 1 and 2 OpenMP threads, the peers at 1 and 2 MPI ranks (through
# ../shared/peers/run.sh), cases interleaved and repeated; prints JSON (all samples and medians)
# and a markdown table of the ratios kdem / LAMMPS (against LAMMPS' faster newton setting).
#
# usage: perf/compare_lammps.sh [--build DIR] [--scenes "dense settle"] [--sizes "32768 262144"] [--laws "hooke hertz-mindlin"]
#                               [--repeat R] [--warm W] [--steps S] [--no-liggghts] [--newton on|off|both]
#                               [--threads "1 2"] [--out FILE.json]
#   --build   build directory holding perf/kdem_bench_dense (default: build)
#   --scenes  peer scenes (default dense): dense = periodic packing; settle = loose lattice in a
#             box of six walls under gravity (kdem_bench_dense --scene settle)
#   --warm/--steps default 200/1000 (as run.sh); use e.g. --warm 50 --steps 200 for 262144
#   --newton  LAMMPS newton setting(s) to run (default both; the faster one is compared)
# Environment: KDEM_PEERS (default <repo>/../shared/peers), KDEM_PEER_DATA (default
# ~/.cache/kdem/peers; the data files are made there with make_data.sh when missing).
# Needs the Debian packages lammps and liggghts (NOT installed by this script or CI):
#   apt-get install -y --no-install-recommends -o DPkg::Lock::Timeout=600 lammps liggghts
# (without --no-install-recommends apt pulls in paraview, which removes libvtk9-dev)
# The machine should be otherwise idle: every sample records the load average before it.
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
build=$repo/build scenes="dense" sizes="32768" laws="hooke hertz-mindlin" repeat=3 warm=200 steps=1000
liggghts=1 newton=both threads="1 2" out=""
while [ $# -gt 0 ]; do
  case $1 in
    --build) build=$2; shift ;;
    --scenes) scenes=$2; shift ;;
    --sizes) sizes=$2; shift ;;
    --laws) laws=$2; shift ;;
    --repeat) repeat=$2; shift ;;
    --warm) warm=$2; shift ;;
    --steps) steps=$2; shift ;;
    --no-liggghts) liggghts=0 ;;
    --newton) newton=$2; shift ;;
    --threads) threads=$2; shift ;;
    --out) out=$2; shift ;;
    -h|--help) sed -n '2,22p' "$0"; exit 0 ;;
    *) echo "compare_lammps.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
peers=${KDEM_PEERS:-$repo/../shared/peers}
data_dir=${KDEM_PEER_DATA:-$HOME/.cache/kdem/peers}
bench=$build/perf/kdem_bench_dense
[ -x "$bench" ] || { echo "compare_lammps.sh: $bench not built (ninja -C $build kdem_bench_dense)" >&2; exit 2; }
[ -x "$peers/run.sh" ] || { echo "compare_lammps.sh: no $peers/run.sh (set KDEM_PEERS)" >&2; exit 2; }
command -v lmp >/dev/null || { echo "compare_lammps.sh: lmp not found: apt-get install -y --no-install-recommends -o DPkg::Lock::Timeout=600 lammps liggghts" >&2; exit 2; }
if [ $liggghts = 1 ] && ! command -v liggghts >/dev/null; then
  echo "compare_lammps.sh: liggghts not found, skipping it (apt-get install -y --no-install-recommends liggghts)" >&2; liggghts=0
fi
case $newton in both) newtons="off on" ;; on|off) newtons=$newton ;; *) echo "--newton on|off|both" >&2; exit 2 ;; esac
for scene in $scenes; do
  case $scene in dense|settle) ;; *) echo "compare_lammps.sh: --scenes: dense and/or settle, not $scene" >&2; exit 2 ;; esac
  for n in $sizes; do
    if [ ! -f "$data_dir/${scene}_$n.data" ]; then
      echo "compare_lammps.sh: making the peer data in $data_dir ($peers/make_data.sh)" >&2
      "$peers/make_data.sh" "$data_dir" >&2
    fi
    [ -f "$data_dir/${scene}_$n.data" ] || { echo "compare_lammps.sh: no ${scene}_$n.data in $data_dir" >&2; exit 2; }
  done
done

samples=$(mktemp)
load() { cut -d' ' -f1 /proc/loadavg; }
# Runs a command, prints its stdout, and writes "wall_s cpu_s" of it and its children to $timing.
timing=$(mktemp)
trap 'rm -f "$samples" "$timing"' EXIT
timed() {
  python3 -c '
import resource, subprocess, sys, time
t = time.monotonic()
r = subprocess.run(sys.argv[2:], stdout=subprocess.PIPE, check=True)
w = time.monotonic() - t
u = resource.getrusage(resource.RUSAGE_CHILDREN)
open(sys.argv[1], "w").write("%.3f %.3f\n" % (w, u.ru_utime + u.ru_stime))
sys.stdout.write(r.stdout.decode())' "$timing" "$@"
}
# CPU use of the last timed command: cpu / (wall x cores)
util() { awk -v c="$1" '{printf "%.3f", $2 / ($1 * c)}' "$timing"; }
# One sample = one JSON line: {"code","law","N","cores","newton","psps","load","rep",...}
for rep in $(seq 1 "$repeat"); do
 for scene in $scenes; do
  for n in $sizes; do
    data=$data_dir/${scene}_$n.data
    for law in $laws; do
      for t in $threads; do
        l=$(load)
        line=$(OMP_NUM_THREADS=$t OMP_PROC_BIND=spread OMP_PLACES=threads \
               "$bench" --scene "$scene" --data "$data" --law "$law" --warm "$warm" --steps "$steps" 2>/dev/null)
        echo "$line" | python3 -c "import json,sys; d=json.loads(sys.stdin.read()); print(json.dumps({'code':'kdem','scene':'$scene','law':d['law'],'N':d['N'],'cores':$t,'newton':None,'psps':d['particle_steps_per_second'],'load':$l,'rep':$rep,'rebuilds':d['rebuilds'],'memory_bytes_per_grain':d['memory_bytes_per_grain'],'rss_growth_bytes_per_grain':d['rss_growth_bytes_per_grain'],'cpu_utilisation':d['cpu_utilisation'],'breakdown_seconds':d.get('breakdown_seconds'),'git_hash':d['git_hash']}))" >> "$samples"
        echo "rep $rep: kdem $scene $law N=$n threads=$t: $(tail -1 "$samples" | python3 -c 'import json,sys; d=json.load(sys.stdin); print("%.4g psps (cpu use %.2f)" % (d["psps"], d["cpu_utilisation"]))') (load $l)" >&2
      done
    done
    for np in $threads; do
      for nt in $newtons; do
        l=$(load)
        r=$(timed "$peers/run.sh" lammps "$scene" "$data" "$np" "$warm" "$steps" -var newt "$nt")
        psps=$(echo "$r" | awk '{print $7}') u=$(util "$np")
        echo "{\"code\":\"lammps\",\"scene\":\"$scene\",\"law\":\"hertz-mindlin\",\"N\":$n,\"cores\":$np,\"newton\":\"$nt\",\"psps\":$psps,\"load\":$l,\"rep\":$rep,\"cpu_utilisation\":$u}" >> "$samples"
        echo "rep $rep: lammps $scene newton $nt N=$n ranks=$np: $psps psps (load $l, cpu use $u)" >&2
      done
      if [ $liggghts = 1 ]; then
        l=$(load)
        r=$(timed "$peers/run.sh" liggghts "$scene" "$data" "$np" "$warm" "$steps")
        psps=$(echo "$r" | awk '{print $7}') u=$(util "$np")
        echo "{\"code\":\"liggghts\",\"scene\":\"$scene\",\"law\":\"hertz\",\"N\":$n,\"cores\":$np,\"newton\":\"off\",\"psps\":$psps,\"load\":$l,\"rep\":$rep,\"cpu_utilisation\":$u}" >> "$samples"
        echo "rep $rep: liggghts $scene N=$n ranks=$np: $psps psps (load $l, cpu use $u)" >&2
      fi
    done
  done
 done
done

python3 - "$samples" "$warm" "$steps" "${out}" <<'EOF'
import json, statistics, sys, platform, subprocess
samples = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
warm, steps, out = int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
for s in samples:
    s.setdefault("scene", "dense")
def med(code, n, cores, law=None, newton=None, per_cpu=False):
    # per_cpu: psps / cpu_utilisation, i.e. corrected for time the process did not get a core
    v = [s["psps"] / (s["cpu_utilisation"] if per_cpu else 1.0) for s in samples
         if s["code"] == code and s["scene"] == scene and s["N"] == n and s["cores"] == cores
         and (law is None or s["law"] == law) and (newton is None or s["newton"] == newton)
         and (not per_cpu or s.get("cpu_utilisation"))]
    return (statistics.median(v), len(v)) if v else (None, 0)
sizes = sorted({s["N"] for s in samples})
cores = sorted({s["cores"] for s in samples})
laws = [l for l in ("hooke", "hertz-mindlin", "hertz") if any(s["code"] == "kdem" and s["law"] == l for s in samples)]
scenes = [c for c in ("dense", "settle") if any(s["scene"] == c for s in samples)]
rows = []
for scene, n in [(c, n) for c in scenes for n in sizes]:
    if not any(s["scene"] == scene and s["N"] == n for s in samples):
        continue
    for law in laws:
        row = {"scene": scene, "N": n, "law": law}
        for c in cores:
            k, kn = med("kdem", n, c, law)
            lon, _ = med("lammps", n, c, newton="on")
            loff, _ = med("lammps", n, c, newton="off")
            best = max([x for x in (lon, loff) if x is not None], default=None)
            lig, _ = med("liggghts", n, c)
            kc, _ = med("kdem", n, c, law, per_cpu=True)
            bc = max([x for x in (med("lammps", n, c, newton="on", per_cpu=True)[0],
                                  med("lammps", n, c, newton="off", per_cpu=True)[0]) if x is not None], default=None)
            ut = [s["cpu_utilisation"] for s in samples if s["scene"] == scene and s["N"] == n and s["cores"] == c and s.get("cpu_utilisation")
                  and (s["code"] != "kdem" or s["law"] == law)]
            row.update({f"kdem_per_cpu_{c}": kc, f"lammps_best_per_cpu_{c}": bc,
                        f"ratio_lammps_per_cpu_{c}": (kc / bc) if kc and bc else None,
                        f"cpu_utilisation_min_{c}": min(ut) if ut else None})
            mem = [s["memory_bytes_per_grain"] for s in samples if s["code"] == "kdem" and s["scene"] == scene and s["N"] == n and s["law"] == law]
            row.update({f"kdem_{c}": k, f"samples_{c}": kn, f"lammps_on_{c}": lon, f"lammps_off_{c}": loff,
                        f"lammps_best_{c}": best, f"liggghts_{c}": lig,
                        f"ratio_lammps_{c}": (k / best) if k and best else None,
                        f"ratio_liggghts_{c}": (k / lig) if k and lig else None,
                        "memory_bytes_per_grain": mem[0] if mem else None})
        rows.append(row)
result = {"benchmark": "perf/compare_lammps.sh", "scenes": scenes, "warm_steps": warm, "steps": steps,
          "host": platform.node(), "cpu": platform.processor() or platform.machine(),
          "git_hash": next((s["git_hash"] for s in samples if s.get("git_hash")), None),
          "summary": rows, "samples": samples}
js = json.dumps(result, indent=1)
print(js)
if out:
    open(out, "w").write(js + "\n")
f = lambda x: "-" if x is None else ("%.2f M" % (x / 1e6))
r = lambda x: "-" if x is None else "%.2f" % x
print()
hdr = "| scene | N | law |"
sep = "|---|---|---|"
for c in cores:
    hdr += f" kdem {c}t | LAMMPS {c}r (on / off) | LIGGGHTS {c}r | kdem/LAMMPS {c} | kdem/LIGGGHTS {c} | kdem/LAMMPS {c} per CPU s |"
    sep += "---|---|---|---|---|---|"
print(hdr + " kdem B/grain |")
print(sep + "---|")
for row in rows:
    line = f"| {row['scene']} | {row['N']:,} | {row['law']} |"
    for c in cores:
        line += (f" {f(row[f'kdem_{c}'])} | {f(row[f'lammps_on_{c}'])} / {f(row[f'lammps_off_{c}'])} |"
                 f" {f(row[f'liggghts_{c}'])} | {r(row[f'ratio_lammps_{c}'])} | {r(row[f'ratio_liggghts_{c}'])} |"
                 f" {r(row[f'ratio_lammps_per_cpu_{c}'])} |")
    mb = row["memory_bytes_per_grain"]
    print(line + (" %.0f |" % mb if mb else " - |"))
print()
print("psps = particle-steps/s (median of %s); LAMMPS: pair_style granular hertz/material + tsuji + mindlin;"
      " the ratio uses the faster newton setting; LIGGGHTS: gran model hertz tangential history." %
      ("/".join(sorted({str(row[f'samples_{c}']) for row in rows for c in cores}))))
print("per CPU s: each sample's psps divided by its CPU use (cpu time / (wall x cores); kdem: timed loop,"
      " peers: whole run.sh); a correction for a busy machine, indicative only. Lowest CPU use seen: %s" %
      ", ".join("%d cores %.2f" % (c, min(row[f"cpu_utilisation_min_{c}"] or 0 for row in rows)) for c in cores))
EOF
