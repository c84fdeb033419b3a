#!/usr/bin/env python3
"""ctest: scripts/plot.py makes each PNG exactly when its thermo.csv columns exist.
usage: test_plot_script.py PLOT_PY WORKDIR"""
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
    out = subprocess.run([sys.executable, plot, d, "--out", png], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    made = sorted(os.listdir(png))
    for p in made:
        with open(os.path.join(png, p), "rb") as f:
            assert f.read(8) == b"\x89PNG\r\n\x1a\n", p
    return made


# A servo test with bonds: every plot.
header = ["step", "time", "kinetic_energy", "contacts", "zlo_position", "zhi_position", "zlo_stress", "zhi_stress",
          "mean_wall_stress", "volumetric_strain", "bonds_intact", "bonds_broken"]
rows = [[k, k * 1e-6, 1e-3 / (1 + k), 10 + k, 0.0, 0.01 - 1e-5 * k, 1e3 * k, 1.1e3 * k, 1.05e3 * k, 1e-3 * k,
         100 - k // 3, k // 3] for k in range(30)]
made = run_case("all", header, rows)
assert made == ["broken_bonds_vs_strain.png", "kinetic_energy.png", "mean_stress_vs_volumetric_strain.png",
                "stress_vs_time.png", "wall_positions.png"], made

# A granular gas: kinetic energy only.
made = run_case("gas", ["step", "time", "kinetic_energy", "contacts"], [[k, k * 1e-6, 1.0 / (1 + k), k] for k in range(10)])
assert made == ["kinetic_energy.png"], made

# Missing thermo.csv: exit 2.
out = subprocess.run([sys.executable, plot, os.path.join(work, "nothing")], capture_output=True, text=True)
assert out.returncode == 2 and "not found" in out.stderr, (out.returncode, out.stderr)
print("plot.py OK")
