#!/usr/bin/env python3
"""ctest: scripts/wave_analysis.py on the signals.csv of scenes/verification/wave_chain.toml (a
pre-compressed linear chain, grain 0 driven with a sin^2 pulse; docs/verification.md "Wave
propagation in a chain"). Each method's speed, from the source to "far" and from "near" to
"far", is within 2 % of c = d sqrt(k/m); the JSON holds the report's figures and G0 = rho V^2;
the PNG has drawn lines; bad input exits 2 naming the file, receiver or column.
usage: test_wave_analysis.py KDEM WAVE_ANALYSIS_PY SCENE WORKDIR"""
import csv
import json
import math
import os
import shutil
import subprocess
import sys

import matplotlib.image

kdem, script, scene, work = sys.argv[1:5]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
out = os.path.join(work, "chain")
# A series frame at step 0 and at the last step (tag, position: --distance-from).
r = subprocess.run([kdem, "run", scene, "--out", out, "--quiet", "--set", "output.series_every=100000"],
                   capture_output=True, text=True, env=dict(os.environ, OMP_NUM_THREADS="1"))
assert r.returncode == 0, r.stderr

# The scene's figures: radius 5 mm, density 2000 kg/m^3, spacing 9.99 mm, kn = 1e5 N/m.
d, k = 0.00999, 1.0e5
m = 2000.0 * 4.0 / 3.0 * math.pi * 0.005 ** 3
c = d * math.sqrt(k / m)


def analyse(*args):
    return subprocess.run([sys.executable, script, *args], capture_output=True, text=True)


for source, receiver, gap in (("source", "far", 200), ("near", "far", 150)):
    js = os.path.join(work, f"{source}_{receiver}.json")
    png = os.path.join(work, f"{source}_{receiver}.png")
    p = analyse(out, "--source", source, "--receiver", receiver, "--component", "ux", "--distance", str(gap * d),
                "--density", "1500", "--wave", "compression", "--json", js, "--png", png)
    assert p.returncode == 0, p.stderr
    print(p.stdout, end="")
    with open(js) as f:
        rep = json.load(f)
    assert sorted(rep["methods"]) == ["cross_correlation", "first_arrival", "peak_to_peak"], rep["methods"]
    assert rep["sampling_interval"] == 2.0e-5 and rep["distance"] == gap * d, rep
    for name, meth in rep["methods"].items():
        v = meth["velocity"]
        print(f"{source} -> {receiver}: {name}: {v:.6g} m/s, {100 * (v / c - 1):+.3f} % of d sqrt(k/m) = {c:.6g}")
        assert abs(v / c - 1) < 0.02, (name, v, c)
        assert meth["velocity"] == gap * d / meth["travel_time"], meth
        assert 0 < meth["error"] < 0.01 * meth["travel_time"], meth
        assert abs(meth["M"] / (1500 * v * v) - 1) < 1e-12, meth
        # The report prints the same figures.
        assert f"V = {v:.6g}" in p.stdout, (v, p.stdout)
    rgb = matplotlib.image.imread(png)[:, :, :3]
    coloured = int(((rgb.max(axis=2) - rgb.min(axis=2)) > 0.2).sum())
    assert coloured > 500, coloured

# A shear wave reports G0; without a density, no modulus.
p = analyse(out, "--source", "near", "--receiver", "far", "--component", "ux", "--distance", str(150 * d),
            "--json", os.path.join(work, "plain.json"), "--png", os.path.join(work, "plain.png"))
assert p.returncode == 0, p.stderr
with open(os.path.join(work, "plain.json")) as f:
    rep = json.load(f)
assert rep["density"] is None and all("G0" not in x for x in rep["methods"].values()), rep
p = analyse(out, "--source", "near", "--receiver", "far", "--component", "ux", "--distance", str(150 * d),
            "--density", "1500", "--png", os.path.join(work, "g0.png"))
assert p.returncode == 0 and "G0 = " in p.stdout, (p.returncode, p.stdout, p.stderr)

# The distance from the groups' centroids in series.h5 (frames at steps 0 and 1600; the window
# starts at t = 0: frame 0, where grains 0 and 200 are 200 d apart).
js = os.path.join(work, "from.json")
p = analyse(out, "--source", "source", "--receiver", "far", "--component", "ux", "--distance-from", scene,
            "--json", js, "--png", os.path.join(work, "from.png"))
assert p.returncode == 0, p.stderr
with open(js) as f:
    rep = json.load(f)
assert rep["distance_frame"] == 0 and abs(rep["distance"] / (200 * d) - 1) < 1e-12, rep["distance"]
assert "(group centroids, series.h5 frame 0)" in p.stdout, p.stdout
assert all(abs(x["velocity"] / c - 1) < 0.02 for x in rep["methods"].values()), rep["methods"]
# A scene without the receiver's group.
with open(scene) as f:
    text = f.read()
lacking = os.path.join(work, "lacking.toml")
with open(lacking, "w") as f:
    f.write(text.replace('name = "far"', 'name = "distant"'))

# Bad input: exit 2 and a message naming what is wrong.
base = ["--source", "near", "--receiver", "far", "--component", "ux", "--distance", "1.0"]
cases = [
    ([os.path.join(work, "nowhere")] + base, "signals.csv not found"),
    ([out, "--source", "near", "--receiver", "farr", "--component", "ux", "--distance", "1"],
     "unknown receiver 'farr'; receivers: source, near, far"),
    ([out, "--source", "near", "--receiver", "far", "--component", "uw", "--distance", "1"],
     "--component uw: not one of"),
    ([out] + base[:-1] + ["-1"], "--distance -1.0: must be > 0"),
    ([out] + base + ["--phase", "shake"], "no [[phase]] named 'shake'"),
    ([out] + base + ["--grain-density", "2000"], "thermo.csv: no column porosity"),
    ([out] + base + ["--threshold", "1.5"], "--threshold 1.5: must be in (0, 1)"),
    ([out, "--source", "near", "--receiver", "tip", "--component", "ux", "--distance-from", scene],
     "unknown receiver 'tip'"),
    ([out] + base[:-2] + ["--distance-from", os.path.join(work, "none.toml")], "none.toml: cannot read"),
    ([out] + base[:-2] + ["--distance-from", lacking], "lacking.toml: no [[group]] named 'far'"),
]
for args, want in cases:
    p = analyse(*args)
    assert p.returncode == 2 and want in p.stderr, (args, p.returncode, p.stderr)
# A signals.csv without one receiver's column of the component asked for.
cut = os.path.join(work, "cut")
os.makedirs(cut)
with open(os.path.join(out, "signals.csv")) as f:
    table = list(csv.reader(f))
drop = table[0].index("far_ux")
with open(os.path.join(cut, "signals.csv"), "w", newline="") as f:
    csv.writer(f).writerows([row[:drop] + row[drop + 1:] for row in table])
p = analyse(cut, *base)
assert p.returncode == 2 and "no column far_ux" in p.stderr, (p.returncode, p.stderr)
p = analyse(cut, "--source", "near", "--receiver", "far", "--component", "vx", "--distance-from", scene)
assert p.returncode == 2 and "cut/series.h5 not found" in p.stderr, (p.returncode, p.stderr)
print("PASS")
