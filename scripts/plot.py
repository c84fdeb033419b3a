#!/usr/bin/python3
"""PNG plots from a kdem run's thermo.csv (docs/output.md, "Plots").

usage: scripts/plot.py OUTDIR [--out PNGDIR] [--data FILE.json]

OUTDIR is a run's output directory (the one holding thermo.csv) or the thermo.csv itself.
Each plot is made only when its columns exist:
  stress_vs_time.png                 <wall>_stress (walls: <wall>_position, _stress and _target
                                     columns), mean_wall_stress, and the sample stress
                                     (stress_xx, stress_yy, stress_zz, mean_stress) against time
  mean_stress_vs_volumetric_strain.png  mean_wall_stress (else mean_stress) against the
                                     volumetric strain, one line per phase
  wall_positions.png                 <wall>_position against time
  kinetic_energy.png                 kinetic_energy against time (log scale when positive)
  broken_bonds_vs_strain.png         bonds_broken against the volumetric strain, one line per
                                     phase (else against time)
The volumetric strain (compression +) is the volumetric_strain column (walls), else
1 - V / V0 from sample_volume (the first row with V > 0 as V0; membrane runs). Plots against
the strain draw each [[phase]] (from summary.json beside thermo.csv) as its own line, so a
phase with reset_strain never draws a line back to zero.
--data FILE.json also writes every plotted line as {png: {"x": label, "lines": {label: [xs, ys]}}}
(tests read it back). Needs matplotlib (Debian: python3-matplotlib): run with a python3 that
lacks it, the script runs itself again with /usr/bin/python3. Prints the files it wrote.
"""
import argparse
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from thermo_series import (pyplot, read_phases, read_thermo, segment_lines, segments,  # noqa: E402
                           volumetric_strain, wall_names)


def build_plots(header, c, phases):
    """The plots a thermo table makes, as data: [{"name", "title", "x", "y", "lines":
    {label: [xs, ys]}, "styles": {label: fmt}, "legend", "log_y"}]."""
    t = c.get("time") or c.get("step")
    tlabel = "time (s)" if "time" in c else "step"
    steps = c.get("step") or list(range(len(t)))
    plots = []

    def plot(name, title, xlabel, ylabel):
        p = {"name": name, "title": title, "x": xlabel, "y": ylabel, "lines": {}, "styles": {}, "legend": False,
             "log_y": False}
        plots.append(p)
        return p

    walls = wall_names(header)
    sample = [h for h in ("stress_xx", "stress_yy", "stress_zz", "mean_stress") if h in c]
    if walls or "mean_wall_stress" in c or sample:
        p = plot("stress_vs_time.png", "Stresses", tlabel, "stress (Pa, compression +)")
        for w in walls:
            p["lines"][w] = [t, c[w + "_stress"]]
        if "mean_wall_stress" in c:
            p["lines"]["mean_wall_stress"] = [t, c["mean_wall_stress"]]
            p["styles"]["mean_wall_stress"] = "k--"
        for h in sample:
            p["lines"][h] = [t, c[h]]
            p["styles"][h] = ":" if h != "mean_stress" else "-."
        p["legend"] = True

    ev = volumetric_strain(c)
    segs = segments(steps, phases, ev) if ev is not None else None
    mean = "mean_wall_stress" if "mean_wall_stress" in c else ("mean_stress" if "mean_stress" in c else None)
    if mean and ev is not None:
        p = plot("mean_stress_vs_volumetric_strain.png", "Mean stress vs volumetric strain",
                 "volumetric strain (compression +)", mean.replace("_", " ") + " (Pa)")
        p["lines"] = segment_lines(mean, ev, c[mean], segs)
        p["legend"] = len(segs) > 1

    if walls:
        p = plot("wall_positions.png", "Wall positions", tlabel, "wall position (m)")
        for w in walls:
            p["lines"][w] = [t, c[w + "_position"]]
        p["legend"] = True

    if "kinetic_energy" in c:
        p = plot("kinetic_energy.png", "Kinetic energy", tlabel, "kinetic energy (J)")
        ke = c["kinetic_energy"]
        p["lines"]["kinetic_energy"] = [t, ke]
        p["log_y"] = bool(ke) and all(v > 0 for v in ke)

    if "bonds_broken" in c:
        if ev is not None:
            p = plot("broken_bonds_vs_strain.png", "Broken bonds", "volumetric strain (compression +)", "broken bonds")
            p["lines"] = segment_lines("bonds_broken", ev, c["bonds_broken"], segs)
            p["legend"] = len(segs) > 1
        else:
            p = plot("broken_bonds_vs_strain.png", "Broken bonds", tlabel, "broken bonds")
            p["lines"]["bonds_broken"] = [t, c["bonds_broken"]]
    return plots


def draw(plt, p, path):
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.set_title(p["title"])
    ax.set_xlabel(p["x"])
    ax.set_ylabel(p["y"])
    for label, (x, y) in p["lines"].items():
        style = p["styles"].get(label)
        ax.plot(x, y, *([style] if style else []), label=label)
    if p["log_y"]:
        ax.set_yscale("log")
    if p["legend"]:
        ax.legend(fontsize="small")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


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
    plt = pyplot(__file__)
    base = os.path.dirname(thermo) or "."
    outdir = a.out or os.path.join(base, "plots")
    os.makedirs(outdir, exist_ok=True)
    header, c = read_thermo(thermo)
    plots = build_plots(header, c, read_phases(thermo))
    written = []
    for p in plots:
        path = os.path.join(outdir, p["name"])
        draw(plt, p, path)
        written.append(path)
    if a.data:
        data = {p["name"]: {"x": p["x"], "lines": {k: [list(x), list(y)] for k, (x, y) in p["lines"].items()}}
                for p in plots}
        with open(a.data, "w") as f:
            json.dump(data, f, allow_nan=True)
    for p in written:
        print(p)
    if not written:
        print("plot.py: no plottable columns in " + thermo, file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
