#!/usr/bin/env python3
"""ctest: the data series scripts/plot.py and scripts/plot_walls.py draw (their build_plots /
build_panels, imported: no matplotlib needed), and how the scripts start without matplotlib.
- No wall is made of a sample column: mean_stress (a membrane's or the sample's) is not a wall
  "mean"; walls are the names with both NAME_position and NAME_stress.
- Plots against the volumetric strain draw one line per [[phase]] (summary.json beside
  thermo.csv), so a phase with reset_strain never joins the previous phase's end to its zero;
  without summary.json a reset seen in the strain splits the line.
- A python3 without matplotlib runs the script again with /usr/bin/python3 (when that has it),
  or exits 1 naming python3-matplotlib.
usage: test_plot_series.py SCRIPTS_DIR WORKDIR"""
import json
import os
import shutil
import subprocess
import sys

scripts, work = os.path.abspath(sys.argv[1]), sys.argv[2]
sys.path.insert(0, scripts)
import plot  # noqa: E402
import plot_walls  # noqa: E402
import thermo_series  # noqa: E402

shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)

# A six-wall servo test with the sample stress: phase "seat" (rows at steps 0..40, strain up to
# 0.004), phase "press" with reset_strain (rows at steps 50..100: the strain counts from 0 again).
walls = ["xlo", "xhi", "ylo", "yhi", "zlo", "zhi"]
header = ["step", "time", "kinetic_energy", "contacts"]
for w in walls:
    header += [w + "_position", w + "_force", w + "_stress", w + "_target"]
header += ["mean_wall_stress", "volumetric_strain", "stress_xx", "stress_yy", "stress_zz", "mean_stress",
           "sample_volume"]
steps = list(range(0, 110, 10))
rows = []
for s in steps:
    ev = 1e-4 * s if s <= 40 else 5e-5 * (s - 40)
    r = {"step": s, "time": s * 1e-3, "kinetic_energy": 1.0, "contacts": 10, "mean_wall_stress": 1e3 * s,
         "volumetric_strain": ev, "stress_xx": 1.0, "stress_yy": 1.0, "stress_zz": 1.0, "mean_stress": 2e3 * s,
         "sample_volume": 1.0}
    for w in walls:
        r.update({w + "_position": 0.0, w + "_force": 2.0 * s, w + "_stress": 1e3 * s, w + "_target": 4.0 * s})
    rows.append(r)
cols = {h: [float(r[h]) for r in rows] for h in header}
phases = [("seat", 0, 40), ("press", 40, 100)]

assert thermo_series.wall_names(header) == walls, thermo_series.wall_names(header)
assert thermo_series.segments(steps, phases) == [("seat", [0, 1, 2, 3, 4]), ("press", [5, 6, 7, 8, 9, 10])]

plots = {p["name"]: p for p in plot.build_plots(header, cols, phases)}
st = plots["stress_vs_time.png"]["lines"]
assert "mean" not in st and sorted(st) == sorted(walls + ["mean_wall_stress", "stress_xx", "stress_yy", "stress_zz",
                                                          "mean_stress"]), sorted(st)
ms = plots["mean_stress_vs_volumetric_strain.png"]["lines"]
assert sorted(ms) == ["mean_wall_stress: press", "mean_wall_stress: seat"], sorted(ms)
assert ms["mean_wall_stress: seat"][0] == [0.0, 1e-3, 2e-3, 3e-3, 4e-3]
assert ms["mean_wall_stress: press"][0][0] == 5e-4 and ms["mean_wall_stress: press"][1][0] == 5e4
for label, (x, y) in ms.items():  # within a phase the strain never falls back
    assert all(b >= a for a, b in zip(x, x[1:])), (label, x)

panels = plot_walls.build_panels(header, cols, phases)
wp = panels[2]["lines"]
assert "mean" not in wp and "mean target" not in wp, sorted(wp)
assert sorted(w for w in wp if not w.endswith(" target")) == sorted(walls), sorted(wp)
assert wp["zhi target"][1][1] == 4.0 * 10 / (2.0 * 10 / 1e4) / 1e3  # target force / face area, kPa
sp = panels[1]["lines"]
assert sorted(sp) == ["mean wall stress: press", "mean wall stress: seat"], sorted(sp)
assert sp["mean wall stress: seat"][0][-1] == 0.4 and sp["mean wall stress: press"][0][0] == 5e-2

# Without summary.json: the strain's fall back to zero splits the line.
segs = thermo_series.segments(steps, [], cols["volumetric_strain"])
assert [rows for _, rows in segs] == [[0, 1, 2, 3, 4], [5, 6, 7, 8, 9, 10]], segs
plots = {p["name"]: p for p in plot.build_plots(header, cols, [])}
assert sorted(plots["mean_stress_vs_volumetric_strain.png"]["lines"]) == ["mean_wall_stress: part 1",
                                                                         "mean_wall_stress: part 2"]
# One phase, or none and a strain that only grows: one line, named as the column.
mono = dict(cols, volumetric_strain=[1e-4 * s for s in steps])
assert list({p["name"]: p for p in plot.build_plots(header, mono, [])}["mean_stress_vs_volumetric_strain.png"]
            ["lines"]) == ["mean_wall_stress"]

# read_phases: from summary.json beside thermo.csv.
d = os.path.join(work, "run")
os.makedirs(d)
with open(os.path.join(d, "thermo.csv"), "w") as f:
    f.write(",".join(header) + "\n")
    for r in rows:
        f.write(",".join(str(r[h]) for h in header) + "\n")
with open(os.path.join(d, "summary.json"), "w") as f:
    json.dump({"phases": [{"name": n, "start_step": a, "end_step": b} for n, a, b in phases]}, f)
assert thermo_series.read_phases(os.path.join(d, "thermo.csv")) == phases
assert thermo_series.read_phases(os.path.join(work, "nowhere", "thermo.csv")) == []

# Both scripts are executable and start with Debian's python3.
for name in ("plot.py", "plot_walls.py"):
    path = os.path.join(scripts, name)
    assert os.access(path, os.X_OK), name + " is not executable"
    with open(path) as f:
        assert f.readline().strip() == "#!/usr/bin/python3", name

# A python3 without matplotlib (hidden from this one): a clear message, exit 1 ...
hide = ("import runpy, sys; sys.modules['matplotlib'] = None; sys.argv = [{0!r}] + sys.argv[1:]; "
        "runpy.run_path({0!r}, run_name='__main__')")
for name, args in (("plot.py", [d, "--out", os.path.join(work, "png")]),
                   ("plot_walls.py", [os.path.join(d, "thermo.csv"), "--out", os.path.join(work, "w.png")])):
    path = os.path.join(scripts, name)
    env = dict(os.environ, KDEM_PLOT_REEXEC="1")
    r = subprocess.run([sys.executable, "-c", hide.format(path)] + args, env=env, capture_output=True, text=True)
    assert r.returncode == 1 and "matplotlib is not installed" in r.stderr and "python3-matplotlib" in r.stderr, (
        name, r.returncode, r.stderr)
    # ... or, where Debian's python3 has matplotlib, the script runs again with it.
    deb = thermo_series.DEBIAN_PYTHON
    has = os.access(deb, os.X_OK) and subprocess.run([deb, "-c", "import matplotlib"]).returncode == 0
    if has and os.path.realpath(sys.executable) != os.path.realpath(deb):
        r = subprocess.run([sys.executable, "-c", hide.format(path)] + args, capture_output=True, text=True)
        assert r.returncode == 0, (name, r.stderr)
        print(f"{name}: re-run with {deb}: {r.stdout.strip()}")
    else:
        print(f"{name}: re-run with {deb} not checked (this python3 is it, or it has no matplotlib)")
print("plot series OK")
