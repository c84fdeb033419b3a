#!/usr/bin/env python3
"""ctest: shear and compression waves along an axis of a simple-cubic lattice of equal
Hertz-Mindlin grains under isotropic stress p, measured with scripts/wave_analysis.py, within
2 % of the effective-medium speeds of docs/waves.md "Simple-cubic Hertzian lattice":
c_p = d sqrt(k_n / m), c_s = d sqrt(k_t / (2 m)) (spins free), k_n = 2 E* a, k_t = 8 G* a,
a = sqrt(R* delta), the overlap delta from Hertz at the contact force F = p d^2. A second
shear run with every spin held gives c_s = d sqrt(k_t / m).
The lattice is NX x NX x NZ grains in a periodic box that fits it exactly (spacing d = 2R - delta):
it starts in equilibrium at p, checked by the step-0 mean_stress. Layer 0 is driven with a sin^2
displacement pulse (along x: shear; along z: compression), layers NEAR and FAR are receivers.
usage: test_sc_lattice_waves.py KDEM WAVE_ANALYSIS_PY WORKDIR"""
import csv
import json
import math
import os
import shutil
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from sc_lattice import FAR, NEAR, PER_LAYER, figures, p, scene_text, write_grains  # noqa: E402

kdem, script, work = sys.argv[1:4]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)

NZ = 200
d, delta, a, k_n, k_t, m = figures()
c_p = d * math.sqrt(k_n / m)
c_s = d * math.sqrt(k_t / (2 * m))
c_s_held = d * math.sqrt(k_t / m)
print(f"delta = {delta:.6g} m, d = {d:.9g} m, a = {a:.6g} m, k_n = {k_n:.6g} N/m, k_t = {k_t:.6g} N/m")
print(f"closed forms: c_p = {c_p:.6g} m/s, c_s = {c_s:.6g} m/s (spins held: {c_s_held:.6g} m/s)")
write_grains(os.path.join(work, "lattice.csv"), d, NZ)


def scene(name, drive, c, spins_held):
    """The scene of one run: the pulse lasts 40 layer crossings at speed c; the run ends when it
    has passed FAR (before the wave sent backwards from layer 0 through the periodic face
    arrives there)."""
    dt = 0.05 * math.sqrt(m / k_n)
    T = 40 * d / c
    steps = int(((FAR + 45) * d / c) / dt)
    A = 2.0e-3 * delta
    held = ""
    if spins_held:
        rest = [t for t in range(PER_LAYER, NZ * PER_LAYER)]
        held = f'\n[[group]]\nname = "spinless"\nids = {rest}\nangular_velocity = [0.0, 0.0, 0.0]\n'
    text = scene_text(d, NZ, dt, steps, A, T, drive, extra_groups=held, extra_output=f'dir = "out_{name}"\n')
    path = os.path.join(work, name + ".toml")
    with open(path, "w") as f:
        f.write(text)
    return path, T


pulse = '"time < T ? A * sin(_pi * time / T)^2 : 0"'
runs = [("shear", f"[{pulse}, 0.0, 0.0]", "ux", c_s, False, "shear"),
        ("compression", f"[0.0, 0.0, {pulse}]", "uz", c_p, False, "compression"),
        ("shear_spins_held", f"[{pulse}, 0.0, 0.0]", "ux", c_s_held, True, "shear")]
rho_bulk = m / d ** 3
failed = []
for name, drive, comp, c, held, wave in runs:
    path, T = scene(name, drive, c, held)
    out = os.path.join(work, "out_" + name)
    r = subprocess.run([kdem, "run", path, "--out", out, "--quiet"], capture_output=True, text=True,
                       env=dict(os.environ, OMP_NUM_THREADS="1"))
    assert r.returncode == 0, (name, r.stderr)
    with open(os.path.join(out, "thermo.csv")) as f:
        row0 = next(csv.DictReader(f))
    # The lattice starts in equilibrium at p: the closed-form overlap is the stress's.
    assert abs(float(row0["mean_stress"]) / p - 1) < 1e-6, (name, row0["mean_stress"])
    js = os.path.join(work, name + ".json")
    q = subprocess.run([sys.executable, script, out, "--source", "near", "--receiver", "far", "--component", comp,
                        "--distance", repr((FAR - NEAR) * d), "--density", repr(rho_bulk), "--wave", wave,
                        "--json", js],
                       capture_output=True, text=True)
    assert q.returncode == 0, (name, q.stderr)
    print(q.stdout, end="")
    with open(js) as f:
        rep = json.load(f)
    for meth, v in rep["methods"].items():
        ratio = v["velocity"] / c
        print(f"{name}: {meth}: {v['velocity']:.6g} m/s against {c:.6g} m/s ({100 * (ratio - 1):+.3f} %)")
        if abs(ratio - 1) >= 0.02:
            failed.append((name, meth, v["velocity"], c))
assert not failed, failed
print("PASS")
