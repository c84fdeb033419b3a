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

kdem, script, work = sys.argv[1:4]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)

# Glass beads, radius 1 mm, at p = 100 kPa.
R, rho_s, E, nu, p = 1.0e-3, 2500.0, 7.0e10, 0.25, 1.0e5
NX, NZ, NEAR, FAR = 3, 200, 20, 70
E_star = E / (2 * (1 - nu * nu))  # two equal grains: 1 / E* = 2 (1 - nu^2) / E
G = E / (2 * (1 + nu))
G_star = G / (2 * (2 - nu))  # 1 / G* = 2 (2 - nu) / G
R_star = R / 2
delta = 0.0
for _ in range(50):  # F(delta) = (4/3) E* sqrt(R*) delta^1.5 = p d^2, d = 2R - delta
    delta = (p * (2 * R - delta) ** 2 / (4.0 / 3.0 * E_star * math.sqrt(R_star))) ** (2.0 / 3.0)
d = 2 * R - delta
a = math.sqrt(R_star * delta)
k_n, k_t = 2 * E_star * a, 8 * G_star * a
m = rho_s * 4.0 / 3.0 * math.pi * R ** 3
c_p = d * math.sqrt(k_n / m)
c_s = d * math.sqrt(k_t / (2 * m))
c_s_held = d * math.sqrt(k_t / m)
print(f"delta = {delta:.6g} m, d = {d:.9g} m, a = {a:.6g} m, k_n = {k_n:.6g} N/m, k_t = {k_t:.6g} N/m")
print(f"closed forms: c_p = {c_p:.6g} m/s, c_s = {c_s:.6g} m/s (spins held: {c_s_held:.6g} m/s)")

per_layer = NX * NX
with open(os.path.join(work, "lattice.csv"), "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["tag", "x", "y", "z", "radius"])
    for k in range(NZ):
        for j in range(NX):
            for i in range(NX):
                w.writerow([k * per_layer + j * NX + i, repr((i + 0.5) * d), repr((j + 0.5) * d), repr((k + 0.5) * d),
                            repr(R)])


def layer(k):
    return list(range(k * per_layer, (k + 1) * per_layer))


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
        rest = [t for t in range(per_layer, NZ * per_layer)]
        held = f'\n[[group]]\nname = "spinless"\nids = {rest}\nangular_velocity = [0.0, 0.0, 0.0]\n'
    text = f"""
[run]
dt = {dt!r}
steps = {steps}
thermo_every = {steps}
[variables]
A = {A!r}
T = {T!r}
[domain]
box = [[0.0, {NX * d!r}], [0.0, {NX * d!r}], [0.0, {NZ * d!r}]]
periodic = true
gravity = [0.0, 0.0, 0.0]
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
displacement = {drive}
[[group]]
name = "near"
ids = {layer(NEAR)}
[[group]]
name = "far"
ids = {layer(FAR)}
{held}
[output]
dir = "out_{name}"
receivers = ["source", "near", "far"]
"""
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
