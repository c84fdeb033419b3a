#!/usr/bin/python3
"""Error of the measured shear-wave speed against run time: the simple-cubic Hertz-Mindlin
lattice of tests/verification/test_sc_lattice_waves.py (tests/support/sc_lattice.py: glass,
R = 1 mm, 100 kPa, 3 x 3 x NZ grains in a periodic box), its shear speed c_s = d sqrt(k_t / (2 m)) (docs/waves.md), measured
with scripts/wave_analysis.py between layers 20 and 70, swept over the time step (in units of
sqrt(m / k_n)) and over the pulse length (layer crossings of the sin^2 pulse: its wavelength
over the grain size). Prints a table (CPU: the kdem run's user + system time, one thread);
--json FILE writes the raw figures.
usage: perf/wave_convergence.py KDEM WAVE_ANALYSIS_PY WORKDIR [--json FILE]"""
import argparse
import json
import math
import os
import resource
import shutil
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "support"))
from sc_lattice import FAR, NEAR, PER_LAYER, figures, scene_text, write_grains  # noqa: E402


def run(kdem, script, work, dt_factor, crossings):
    """One shear run: (figures per method, wall time of kdem)."""
    d, delta, _, k_n, k_t, m = figures()
    c = d * math.sqrt(k_t / (2 * m))
    nz = max(200, FAR + 2 * crossings + 60)
    name = f"dt{dt_factor:g}_n{crossings}"
    here = os.path.join(work, name)
    os.makedirs(here)
    write_grains(os.path.join(here, "lattice.csv"), d, nz)
    dt = dt_factor * math.sqrt(m / k_n)
    T = crossings * d / c
    steps = int(((FAR + crossings + 5) * d / c) / dt)
    drive = '["time < T ? A * sin(_pi * time / T)^2 : 0", 0.0, 0.0]'
    with open(os.path.join(here, "scene.toml"), "w") as f:
        f.write(scene_text(d, nz, dt, steps, 2.0e-3 * delta, T, drive))
    out = os.path.join(here, "out")
    t0, c0 = time.perf_counter(), resource.getrusage(resource.RUSAGE_CHILDREN)
    r = subprocess.run([kdem, "run", os.path.join(here, "scene.toml"), "--out", out, "--quiet"], capture_output=True,
                       text=True, env=dict(os.environ, OMP_NUM_THREADS="1"))
    wall = time.perf_counter() - t0
    c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)
    if r.returncode != 0:
        sys.exit(f"{name}: kdem failed: {r.stderr}")
    js = os.path.join(here, "wave.json")
    q = subprocess.run([sys.executable, script, out, "--source", "near", "--receiver", "far", "--component", "ux",
                        "--distance", repr((FAR - NEAR) * d), "--json", js, "--png", os.path.join(here, "wave.png")],
                       capture_output=True, text=True)
    if q.returncode != 0:
        sys.exit(f"{name}: wave_analysis.py failed: {q.stderr}")
    with open(js) as f:
        rep = json.load(f)
    return {"dt_factor": dt_factor, "dt": dt, "pulse_layers": crossings, "steps": steps, "grains": nz * PER_LAYER,
            "wall_s": wall, "cpu_s": cpu, "c_s": c,
            "error": {k: v["velocity"] / c - 1 for k, v in rep["methods"].items()}}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("kdem")
    ap.add_argument("script")
    ap.add_argument("work")
    ap.add_argument("--json")
    a = ap.parse_args()
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    rows = [run(a.kdem, a.script, a.work, f, 40) for f in (0.02, 0.05, 0.1, 0.2, 0.3)]
    rows += [run(a.kdem, a.script, a.work, 0.05, n) for n in (5, 10, 20, 80)]
    print("dt/sqrt(m/kn)  pulse (layers)  steps  CPU (s)  first arrival  peak to peak  cross-correlation")
    for r in rows:
        e = r["error"]
        print(f"{r['dt_factor']:13g}  {r['pulse_layers']:14d}  {r['steps']:5d}  {r['cpu_s']:7.2f}  "
              f"{100 * e['first_arrival']:+12.3f} %  {100 * e['peak_to_peak']:+10.3f} %  "
              f"{100 * e['cross_correlation']:+15.3f} %")
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"scene": "simple-cubic hertz-mindlin lattice, tests/verification/test_sc_lattice_waves.py",
                       "rows": rows}, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
