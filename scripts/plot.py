#!/usr/bin/env python3
"""PNG plots from a kdem run's thermo.csv (docs/output.md, "Plots").

usage: python3 scripts/plot.py OUTDIR [--out PNGDIR]

OUTDIR is a run's output directory (the one holding thermo.csv) or the thermo.csv itself.
Each plot is made only when its columns exist:
  stress_vs_time.png                 <wall>_stress (and mean_wall_stress) against time
  mean_stress_vs_volumetric_strain.png  mean_wall_stress against volumetric_strain
  wall_positions.png                 <wall>_position against time
  kinetic_energy.png                 kinetic_energy against time (log scale when positive)
  broken_bonds_vs_strain.png         bonds_broken against volumetric_strain (else time)
Needs matplotlib only (Debian: python3-matplotlib). Prints the files it wrote.
"""
import argparse
import csv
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

    stress = [h for h in header if h.endswith("_stress") and h != "mean_wall_stress"]
    if stress or "mean_wall_stress" in c:
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        for h in stress:
            ax.plot(t, c[h], label=h[: -len("_stress")])
        if "mean_wall_stress" in c:
            ax.plot(t, c["mean_wall_stress"], "k--", label="mean")
        ax.set_xlabel(tlabel)
        ax.set_ylabel("wall stress (Pa, compression +)")
        ax.legend(fontsize="small")
        ax.set_title("Wall stresses")
        save(fig, outdir, "stress_vs_time.png", written)

    if "mean_wall_stress" in c and "volumetric_strain" in c:
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        ax.plot(c["volumetric_strain"], c["mean_wall_stress"])
        ax.set_xlabel("volumetric strain (compression +)")
        ax.set_ylabel("mean wall stress (Pa)")
        ax.set_title("Mean stress vs volumetric strain")
        save(fig, outdir, "mean_stress_vs_volumetric_strain.png", written)

    pos = [h for h in header if h.endswith("_position")]
    if pos:
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        for h in pos:
            ax.plot(t, c[h], label=h[: -len("_position")])
        ax.set_xlabel(tlabel)
        ax.set_ylabel("wall position (m)")
        ax.legend(fontsize="small")
        ax.set_title("Wall positions")
        save(fig, outdir, "wall_positions.png", written)

    if "kinetic_energy" in c:
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        ke = c["kinetic_energy"]
        ax.plot(t, ke)
        if ke and all(v > 0 for v in ke):
            ax.set_yscale("log")
        ax.set_xlabel(tlabel)
        ax.set_ylabel("kinetic energy (J)")
        ax.set_title("Kinetic energy")
        save(fig, outdir, "kinetic_energy.png", written)

    if "bonds_broken" in c:
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        if "volumetric_strain" in c:
            ax.plot(c["volumetric_strain"], c["bonds_broken"])
            ax.set_xlabel("volumetric strain (compression +)")
        else:
            ax.plot(t, c["bonds_broken"])
            ax.set_xlabel(tlabel)
        ax.set_ylabel("broken bonds")
        ax.set_title("Broken bonds")
        save(fig, outdir, "broken_bonds_vs_strain.png", written)

    for p in written:
        print(p)
    if not written:
        print("plot.py: no plottable columns in " + thermo, file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
