#!/usr/bin/env python3
"""ctest: scripts/plot.py makes each PNG exactly when its thermo.csv columns exist, and each
plots the right columns against the right x (read back through --data).
usage: test_plot_script.py PLOT_PY WORKDIR"""
import json
import math
import os
import shutil
import subprocess
import sys

plot, work = sys.argv[1], sys.argv[2]
shutil.rmtree(work, ignore_errors=True)


def run_case(name, header, rows):
    d = os.path.join(work, name)
    os.makedirs(d)
    with open(os.path.join(d, "thermo.csv"), "w") as f:
        f.write(",".join(header) + "\n")
        for r in rows:
            f.write(",".join(str(v) for v in r) + "\n")
    png = os.path.join(d, "png")
    data = os.path.join(d, "data.json")
    out = subprocess.run([sys.executable, plot, d, "--out", png, "--data", data], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    made = sorted(os.listdir(png))
    for p in made:
        with open(os.path.join(png, p), "rb") as f:
            assert f.read(8) == b"\x89PNG\r\n\x1a\n", p
    with open(data) as f:
        lines = json.load(f)
    assert sorted(lines) == made, (sorted(lines), made)
    return made, {k: v["lines"] for k, v in lines.items()}


def col(header, rows, name):
    return [float(r[header.index(name)]) for r in rows]


def same(a, b):
    assert len(a) == len(b), (len(a), len(b))
    for u, v in zip(a, b):
        assert (math.isnan(u) and math.isnan(v)) or abs(u - v) <= 1e-12 * max(1.0, abs(v)), (u, v)


# A servo test with bonds: every plot.
header = ["step", "time", "kinetic_energy", "contacts", "zlo_position", "zhi_position", "zlo_stress", "zhi_stress",
          "mean_wall_stress", "volumetric_strain", "bonds_intact", "bonds_broken"]
rows = [[k, k * 1e-6, 1e-3 / (1 + k), 10 + k, 0.0, 0.01 - 1e-5 * k, 1e3 * k, 1.1e3 * k, 1.05e3 * k, 1e-3 * k,
         100 - k // 3, k // 3] for k in range(30)]
made, lines = run_case("all", header, rows)
assert made == ["broken_bonds_vs_strain.png", "kinetic_energy.png", "mean_stress_vs_volumetric_strain.png",
                "stress_vs_time.png", "wall_positions.png"], made
t = col(header, rows, "time")
ev = col(header, rows, "volumetric_strain")
st = lines["stress_vs_time.png"]
assert sorted(st) == ["mean_wall_stress", "zhi", "zlo"], sorted(st)
same(st["zhi"][0], t)
same(st["zhi"][1], col(header, rows, "zhi_stress"))
same(st["mean_wall_stress"][1], col(header, rows, "mean_wall_stress"))
ms = lines["mean_stress_vs_volumetric_strain.png"]["mean_wall_stress"]
same(ms[0], ev)
same(ms[1], col(header, rows, "mean_wall_stress"))
wp = lines["wall_positions.png"]
assert sorted(wp) == ["zhi", "zlo"]
same(wp["zhi"][1], col(header, rows, "zhi_position"))
same(lines["kinetic_energy.png"]["kinetic_energy"][1], col(header, rows, "kinetic_energy"))
bb = lines["broken_bonds_vs_strain.png"]["bonds_broken"]
same(bb[0], ev)
same(bb[1], col(header, rows, "bonds_broken"))

# A membrane run (no walls): the sample stress, and the volumetric strain 1 - V/V0 from
# sample_volume; bonds against that strain.
header = ["step", "time", "kinetic_energy", "stress_xx", "stress_yy", "stress_zz", "mean_stress", "sample_volume",
          "bonds_broken"]
rows = [[k, k * 1e-6, 1e-3, 1e3 * k, 1e3 * k, 2e3 * k, 4e3 * k / 3, 1e-6 * (1 - 1e-3 * k), k // 4] for k in range(20)]
made, lines = run_case("membrane", header, rows)
assert made == ["broken_bonds_vs_strain.png", "kinetic_energy.png", "mean_stress_vs_volumetric_strain.png",
                "stress_vs_time.png"], made
assert sorted(lines["stress_vs_time.png"]) == ["mean_stress", "stress_xx", "stress_yy", "stress_zz"]
ms = lines["mean_stress_vs_volumetric_strain.png"]["mean_stress"]
same(ms[0], [1e-3 * k for k in range(20)])  # 1 - V/V0
same(ms[1], col(header, rows, "mean_stress"))
same(lines["broken_bonds_vs_strain.png"]["bonds_broken"][0], [1e-3 * k for k in range(20)])

# A granular gas: kinetic energy only; a row cut short by a killed run is skipped.
made, lines = run_case("gas", ["step", "time", "kinetic_energy", "contacts"],
                       [[k, k * 1e-6, 1.0 / (1 + k), k] for k in range(10)] + [[10, 1e-5]])
assert made == ["kinetic_energy.png"], made
same(lines["kinetic_energy.png"]["kinetic_energy"][1], [1.0 / (1 + k) for k in range(10)])

# Missing thermo.csv: exit 2.
out = subprocess.run([sys.executable, plot, os.path.join(work, "nothing")], capture_output=True, text=True)
assert out.returncode == 2 and "not found" in out.stderr, (out.returncode, out.stderr)
print("plot.py OK")
