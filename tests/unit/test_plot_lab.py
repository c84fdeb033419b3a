#!/usr/bin/env python3
"""ctest: scripts/plot_lab.py on a small run's thermo.csv. kdem compresses 64 touching grains
(a 4 x 4 x 4 lattice) in a box of six walls by moving the top wall down; plot_lab.py makes its
five PNGs, and each plots the thermo columns it names against the right x (read back through
--data: the same numbers as thermo.csv, one line per phase).
usage: test_plot_lab.py KDEM PLOT_LAB_PY WORKDIR"""
import csv
import json
import math
import os
import shutil
import subprocess
import sys

import matplotlib
import matplotlib.image

kdem, plot, work = sys.argv[1], sys.argv[2], sys.argv[3]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)

WALLS = "".join(f'\n[[wall]]\nname = "{a}{s}"\naxis = "{a}"\nside = "{s}"\nposition = {p}\n'
                + ('translate = [0.0, 0.0, -0.2]\n' if a + s == "zhi" else "")
                for a in "xyz" for s, p in (("lo", "0.0"), ("hi", "0.0084")))
SCENE = """
[run]
dt = 5.0e-6
steps = 400
thermo_every = 20
seed = 3
[domain]
box = [[-0.003, 0.012], [-0.003, 0.012], [-0.003, 0.012]]
gravity = [0.0, 0.0, 0.0]
[[material]]
name = "glass"
density = 2500.0
youngs_modulus = 7.0e10
poisson_ratio = 0.25
friction = 0.3
[contact]
law = "hooke"
kn = 1.0e4
kt = 2857.0
gamma_n = 200.0
gamma_t = 100.0
[grains]
material = "glass"
generate = { count = 64, radius = 1.05e-3, region = [[0.0, 0.0084], [0.0, 0.0084], [0.0, 0.0084]], method = "lattice", spacing = 2.1e-3 }
[[phase]]
name = "load"
steps = 200
[[phase]]
name = "more"
steps = 200
reset_strain = true
""" + WALLS
with open(os.path.join(work, "scene.toml"), "w") as f:
    f.write(SCENE)
out = os.path.join(work, "out")
r = subprocess.run([kdem, "run", os.path.join(work, "scene.toml"), "--out", out, "--quiet"], capture_output=True,
                   text=True)
assert r.returncode == 0, r.stderr

with open(os.path.join(out, "thermo.csv")) as f:
    rows = list(csv.DictReader(f))
col = {k: [float(r[k]) for r in rows] for k in rows[0]}
assert max(col["axial_strain"]) > 0.005, max(col["axial_strain"])  # the top wall went down
assert max(col["deviator_stress"]) > 0

png = os.path.join(work, "png")
data = os.path.join(work, "data.json")
p = subprocess.run([sys.executable, plot, out, "--out", png, "--data", data], capture_output=True, text=True)
assert p.returncode == 0, p.stderr
want = ["e_log_p.png", "fabric_vs_axial_strain.png", "p_q_path.png", "q_vs_axial_strain.png",
        "volumetric_vs_axial_strain.png"]
assert sorted(os.listdir(png)) == want, os.listdir(png)
for name in want:
    with open(os.path.join(png, name), "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n", name
    # Drawn lines, not only axes: coloured pixels (axes, ticks and text are black, grey, white).
    rgb = matplotlib.image.imread(os.path.join(png, name))[:, :, :3]
    coloured = int(((rgb.max(axis=2) - rgb.min(axis=2)) > 0.2).sum())
    assert coloured > 500, (name, coloured)
with open(data) as f:
    d = json.load(f)


def joined(lines, column):
    """The points of the lines of `column` (one per phase), in order."""
    xs, ys = [], []
    for label, (x, y) in lines.items():
        if label.split(":")[0] == column:
            xs += x
            ys += y
    return xs, ys


def same(a, b):
    assert len(a) == len(b), (len(a), len(b))
    for u, v in zip(a, b):
        assert (math.isnan(u) and math.isnan(v)) or u == v, (u, v)


# One line per phase, labelled by the phase; the rows of both phases together are the table.
assert sorted(d["q_vs_axial_strain.png"]["lines"]) == ["deviator_stress: load", "deviator_stress: more"]
x, y = joined(d["q_vs_axial_strain.png"]["lines"], "deviator_stress")
same(x, col["axial_strain"])
same(y, col["deviator_stress"])
x, y = joined(d["volumetric_vs_axial_strain.png"]["lines"], "strain_volumetric")
same(x, col["axial_strain"])
same(y, col["strain_volumetric"])
x, y = joined(d["p_q_path.png"]["lines"], "deviator_stress")
same(x, col["mean_stress"])
same(y, col["deviator_stress"])
x, y = joined(d["e_log_p.png"]["lines"], "void_ratio")
keep = [i for i, p in enumerate(col["mean_stress"]) if p > 0]
same(x, [col["mean_stress"][i] for i in keep])
same(y, [col["void_ratio"][i] for i in keep])
for c in ("fabric_xx", "fabric_yy", "fabric_zz", "fabric_deviator"):
    x, y = joined(d["fabric_vs_axial_strain.png"]["lines"], c)
    same(x, col["axial_strain"])
    same(y, col[c])
# The second phase resets the strain: its line starts again near zero (one thermo interval of
# the top wall's motion), not where the first ended.
load, more = (d["q_vs_axial_strain.png"]["lines"]["deviator_stress: " + n] for n in ("load", "more"))
assert more[0][0] < 0.25 * load[0][-1], (more[0][0], load[0][-1])


def run_on(columns, *extra):
    """plot_lab.py on a copy of thermo.csv that keeps only `columns`: (rc, stderr, PNGs)."""
    d = os.path.join(work, "cut_" + str(len(columns)) + "_" + str(len(extra)))
    os.makedirs(d)
    with open(os.path.join(out, "thermo.csv")) as f:
        table = list(csv.reader(f))
    keep = [table[0].index(k) for k in columns]
    with open(os.path.join(d, "thermo.csv"), "w", newline="") as f:
        csv.writer(f).writerows([[r[i] for i in keep] for r in table])
    q = subprocess.run([sys.executable, plot, d, "--out", os.path.join(d, "png"), *extra], capture_output=True,
                       text=True)
    pngs = sorted(os.listdir(os.path.join(d, "png"))) if os.path.isdir(os.path.join(d, "png")) else []
    return q.returncode, q.stderr, pngs


# No void ratio: the other four plots, and a note naming the plot and the column.
rest = [k for k in rows[0] if k != "void_ratio"]
rc, err, pngs = run_on(rest)
assert rc == 0, err
assert pngs == [n for n in want if n != "e_log_p.png"], pngs
assert "cannot make e_log_p.png: no column void_ratio" in err, err
# The same with --strict: exit 2, nothing written.
rc, err, pngs = run_on(rest, "--strict")
assert rc == 2 and pngs == [], (rc, pngs)
assert "error" in err and "void_ratio" in err, err
# No lab-test column at all: exit 2 naming what each plot lacks, nothing written.
rc, err, pngs = run_on(["step", "time", "kinetic_energy"])
assert rc == 2 and pngs == [], (rc, pngs)
assert "cannot make q_vs_axial_strain.png: no column axial_strain, deviator_stress" in err, err
assert "none of the lab-test columns" in err, err
# A header without rows: exit 2.
d = os.path.join(work, "no_rows")
os.makedirs(d)
with open(os.path.join(out, "thermo.csv")) as f, open(os.path.join(d, "thermo.csv"), "w") as g:
    g.write(f.readline())
q = subprocess.run([sys.executable, plot, d], capture_output=True, text=True)
assert q.returncode == 2 and "no complete data row" in q.stderr, (q.returncode, q.stderr)
assert not os.path.exists(os.path.join(d, "plots"))
print("PASS")
