#!/usr/bin/python3
"""Plot the bond stress histories of the four closed-form two-grain bond scenes.

Run the scenes first (from the repository root):
    for c in normal shear twist bending; do
        kdem run scenes/verification/bond_$c.toml --out out/bond_$c; done
    python3 scenes/verification/plot_bond_histories.py out docs/bond_histories.png
Each panel shows bond_sigma_max or bond_tau_max (thermo.csv) against the step, the closed form
(1000 Pa per step for the scenes' parameters) and the predicted breakage step; the step in
bond_events.csv is printed in the title.
"""
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

CASES = [
    ("normal", "normal separation", "bond_sigma_max", 2.9995e6, "tension"),
    ("shear", "shear sliding", "bond_tau_max", 9.9995e6, "shear"),
    ("twist", "twist about n", "bond_tau_max", 9.9995e6, "torsion"),
    ("bending", "bending about a tangent", "bond_sigma_max", 2.9995e6, "tension"),
]
RATE = 1000.0  # Pa per step: kb v dt = kb Rb w dt = 1e10 * 0.01 * 1e-5


def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else "out"
    target = sys.argv[2] if len(sys.argv) > 2 else "bond_histories.png"
    fig, axes = plt.subplots(2, 2, figsize=(10, 7))
    for ax, (name, title, column, strength, mode) in zip(axes.flat, CASES):
        d = os.path.join(root, "bond_" + name)
        rows = read_csv(os.path.join(d, "thermo.csv"))
        steps = [float(r["step"]) for r in rows]
        values = [float(r[column]) / 1e6 for r in rows]
        events = read_csv(os.path.join(d, "bond_events.csv"))
        predicted = math.ceil(strength / RATE)
        got = events[0]["step"] + " (" + events[0]["mode"] + ")" if events else "none"
        ax.plot(steps, values, "o", ms=3, label="kdem " + column)
        ax.plot([0, predicted], [0, RATE * predicted / 1e6], "-", lw=1, label="closed form")
        ax.axvline(predicted, color="grey", ls="--", lw=1, label="predicted break %d (%s)" % (predicted, mode))
        ax.set_title("%s: break at step %s" % (title, got))
        ax.set_xlabel("step")
        ax.set_ylabel(column + " (MPa)")
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(target, dpi=120)
    print("wrote", target)


if __name__ == "__main__":
    main()
