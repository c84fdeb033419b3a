#!/usr/bin/env python3
"""PNG plots from a kdem run's thermo.csv (docs/output.md, "Plots").

usage: python3 scripts/plot.py OUTDIR [--out PNGDIR] [--data FILE.json]

OUTDIR is a run's output directory (the one holding thermo.csv) or the thermo.csv itself.
Each plot is made only when its columns exist:
  stress_vs_time.png                 <wall>_stress (walls: a <wall>_position column exists too),
                                     mean_wall_stress, and the sample stress (stress_xx, stress_yy,
                                     stress_zz, mean_stress) against time
  mean_stress_vs_volumetric_strain.png  mean_wall_stress (else mean_stress) against the
                                     volumetric strain
  wall_positions.png                 <wall>_position against time
  kinetic_energy.png                 kinetic_energy against time (log scale when positive)
  broken_bonds_vs_strain.png         bonds_broken against the volumetric strain (else time)
The volumetric strain (compression +) is the volumetric_strain column (walls), else
1 - V / V0 from sample_volume (the first row with V > 0 as V0; membrane runs).
--data FILE.json also writes every plotted line as {png: {"x": label, "lines": {label: [xs, ys]}}}
(tests read it back). Needs matplotlib only (Debian: python3-matplotlib). Prints the files it wrote.
"""
import argparse
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_thermo(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise SystemExit(f"plot.py: {path} is empty")
    header, data = rows[0], rows[1:]
    cols = {name: [] for name in header}
    for r in data:
        if len(r) != len(header):
            continue  # a row cut short by a killed run
        for name, v in zip(header, r):
            try:
                cols[name].append(float(v))
            except ValueError:
                cols[name].append(float("nan"))
    return header, cols


class Plot:
    """One PNG: matplotlib figure plus the plotted data (for --data)."""

    def __init__(self, name, title, xlabel, ylabel):
        self.name, self.lines = name, {}
        self.fig, self.ax = plt.subplots(figsize=(6.4, 4.2))
        self.ax.set_title(title)
        self.ax.set_xlabel(xlabel)
        self.ax.set_ylabel(ylabel)
        self.xlabel = xlabel

    def line(self, x, y, label, *style):
        self.ax.plot(x, y, *style, label=label)
        self.lines[label] = [list(x), list(y)]


def volumetric_strain(c):
    """volumetric_strain column, else 1 - V/V0 from sample_volume; None when neither exists."""
    if "volumetric_strain" in c:
        return c["volumetric_strain"]
    if "sample_volume" in c:
        v = c["sample_volume"]
        v0 = next((x for x in v if x > 0 and not math.isnan(x)), None)
        if v0 is None:
            return None
        return [1.0 - x / v0 if x > 0 else float("nan") for x in v]
    return None


def save(fig, outdir, name, written):
    path = os.path.join(outdir, name)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    written.append(path)


def main(argv=None):
    ap = argparse.ArgumentParser(description="PNG plots from kdem's thermo.csv")
    ap.add_argument("outdir", help="run output directory (or its thermo.csv)")
    ap.add_argument("--out", help="directory for the PNG files (default: OUTDIR/plots)")
    ap.add_argument("--data", help="also write the plotted lines to this JSON file")
    a = ap.parse_args(argv)
    thermo = a.outdir if a.outdir.endswith(".csv") else os.path.join(a.outdir, "thermo.csv")
    if not os.path.isfile(thermo):
        print(f"plot.py: error: {thermo} not found", file=sys.stderr)
        return 2
    base = os.path.dirname(thermo) or "."
    outdir = a.out or os.path.join(base, "plots")
    os.makedirs(outdir, exist_ok=True)
    header, c = read_thermo(thermo)
    t = c.get("time") or c.get("step")
    tlabel = "time (s)" if "time" in c else "step"
    written = []

    plots = []
    walls = [h[: -len("_position")] for h in header if h.endswith("_position")]
    wall_stress = [w + "_stress" for w in walls if w + "_stress" in c]
    sample = [h for h in ("stress_xx", "stress_yy", "stress_zz", "mean_stress") if h in c]
    if wall_stress or "mean_wall_stress" in c or sample:
        p = Plot("stress_vs_time.png", "Stresses", tlabel, "stress (Pa, compression +)")
        for h in wall_stress:
            p.line(t, c[h], h[: -len("_stress")])
        if "mean_wall_stress" in c:
            p.line(t, c["mean_wall_stress"], "mean_wall_stress", "k--")
        for h in sample:
            p.line(t, c[h], h, ":" if h != "mean_stress" else "-.")
        p.ax.legend(fontsize="small")
        plots.append(p)

    ev = volumetric_strain(c)
    mean = "mean_wall_stress" if "mean_wall_stress" in c else ("mean_stress" if "mean_stress" in c else None)
    if mean and ev is not None:
        p = Plot("mean_stress_vs_volumetric_strain.png", "Mean stress vs volumetric strain",
                 "volumetric strain (compression +)", mean.replace("_", " ") + " (Pa)")
        p.line(ev, c[mean], mean)
        plots.append(p)

    if walls:
        p = Plot("wall_positions.png", "Wall positions", tlabel, "wall position (m)")
        for w in walls:
            p.line(t, c[w + "_position"], w)
        p.ax.legend(fontsize="small")
        plots.append(p)

    if "kinetic_energy" in c:
        p = Plot("kinetic_energy.png", "Kinetic energy", tlabel, "kinetic energy (J)")
        ke = c["kinetic_energy"]
        p.line(t, ke, "kinetic_energy")
        if ke and all(v > 0 for v in ke):
            p.ax.set_yscale("log")
        plots.append(p)

    if "bonds_broken" in c:
        if ev is not None:
            p = Plot("broken_bonds_vs_strain.png", "Broken bonds", "volumetric strain (compression +)", "broken bonds")
            p.line(ev, c["bonds_broken"], "bonds_broken")
        else:
            p = Plot("broken_bonds_vs_strain.png", "Broken bonds", tlabel, "broken bonds")
            p.line(t, c["bonds_broken"], "bonds_broken")
        plots.append(p)

    data = {}
    for p in plots:
        save(p.fig, outdir, p.name, written)
        data[p.name] = {"x": p.xlabel, "lines": p.lines}
    if a.data:
        with open(a.data, "w") as f:
            json.dump(data, f, allow_nan=True)

    for p in written:
        print(p)
    if not written:
        print("plot.py: no plottable columns in " + thermo, file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
