#!/usr/bin/python3
"""Error of the measured shear-wave speed against run time: the simple-cubic Hertz-Mindlin
lattice of tests/verification/test_sc_lattice_waves.py (glass, R = 1 mm, 100 kPa, 3 x 3 x NZ
grains in a periodic box), its shear speed c_s = d sqrt(k_t / (2 m)) (docs/waves.md), measured
with scripts/wave_analysis.py between layers 20 and 70, swept over the time step (in units of
sqrt(m / k_n)) and over the pulse length (layer crossings of the sin^2 pulse: its wavelength
over the grain size). Prints a table (CPU: the kdem run's user + system time, one thread);
--json FILE writes the raw figures.
usage: perf/wave_convergence.py KDEM WAVE_ANALYSIS_PY WORKDIR [--json FILE]"""
import argparse
import csv
import json
import math
import os
import resource
import shutil
import subprocess
import sys
import time

R, rho_s, E, nu, p = 1.0e-3, 2500.0, 7.0e10, 0.25, 1.0e5
NX, NEAR, FAR = 3, 20, 70


def lattice():
    """(d, delta, k_n, k_t, m) of the lattice at p (Hertz overlap at F = p d^2)."""
    E_star = E / (2 * (1 - nu * nu))
    G_star = E / (2 * (1 + nu)) / (2 * (2 - nu))
    delta = 0.0
    for _ in range(50):
        delta = (p * (2 * R - delta) ** 2 / (4.0 / 3.0 * E_star * math.sqrt(R / 2))) ** (2.0 / 3.0)
    a = math.sqrt(R / 2 * delta)
    return 2 * R - delta, delta, 2 * E_star * a, 8 * G_star * a, rho_s * 4.0 / 3.0 * math.pi * R ** 3


def run(kdem, script, work, dt_factor, crossings):
    """One shear run: (figures per method, wall time of kdem)."""
    d, delta, k_n, k_t, m = lattice()
    c = d * math.sqrt(k_t / (2 * m))
    nz = max(200, FAR + 2 * crossings + 60)
    per = NX * NX
    name = f"dt{dt_factor:g}_n{crossings}"
    here = os.path.join(work, name)
    os.makedirs(here)
    with open(os.path.join(here, "lattice.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["tag", "x", "y", "z", "radius"])
        for k in range(nz):
            for j in range(NX):
                for i in range(NX):
                    w.writerow([k * per + j * NX + i, repr((i + 0.5) * d), repr((j + 0.5) * d), repr((k + 0.5) * d),
                                repr(R)])
    dt = dt_factor * math.sqrt(m / k_n)
    T = crossings * d / c
    steps = int(((FAR + crossings + 5) * d / c) / dt)
    layer = lambda k: list(range(k * per, (k + 1) * per))  # noqa: E731
    text = f"""[run]
dt = {dt!r}
steps = {steps}
thermo_every = {steps}
[variables]
A = {2.0e-3 * delta!r}
T = {T!r}
[domain]
box = [[0.0, {NX * d!r}], [0.0, {NX * d!r}], [0.0, {nz * d!r}]]
periodic = true
[[material]]
name = "glass"
density = {rho_s!r}
youngs_modulus = {E!r}
poisson_ratio = {nu!r}
friction = 0.5
[contact]
law = "hertz-mindlin"
[grains]
material = "glass"
file = "lattice.csv"
[[group]]
name = "source"
ids = {layer(0)}
displacement = ["time < T ? A * sin(_pi * time / T)^2 : 0", 0.0, 0.0]
[[group]]
name = "near"
ids = {layer(NEAR)}
[[group]]
name = "far"
ids = {layer(FAR)}
[output]
receivers = ["source", "near", "far"]
"""
    with open(os.path.join(here, "scene.toml"), "w") as f:
        f.write(text)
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
    return {"dt_factor": dt_factor, "dt": dt, "pulse_layers": crossings, "steps": steps, "grains": nz * per,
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
