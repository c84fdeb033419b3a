#!/usr/bin/python3
"""The standard lab-test plots from a kdem run's thermo.csv (docs/output.md, "Plots").

usage: scripts/plot_lab.py OUTDIR [--out PNGDIR] [--data FILE.json] [--strict]

OUTDIR is a run's output directory (the one holding thermo.csv) or the thermo.csv itself.
Each plot is made only when its columns exist (the lab-test columns of docs/output.md):
  q_vs_axial_strain.png          deviator_stress q against axial_strain
  volumetric_vs_axial_strain.png strain_volumetric against axial_strain
  p_q_path.png                   deviator_stress q against mean_stress p (the stress path)
  e_log_p.png                    void_ratio e against mean_stress p, p on a log axis (rows with
                                 p > 0 only)
  fabric_vs_axial_strain.png     fabric_xx, fabric_yy, fabric_zz and fabric_deviator against
                                 axial_strain
Strains are compression positive, as kdem writes them. Each [[phase]] (from summary.json beside
thermo.csv) is its own line, labelled "<column>: <phase>", so a phase with reset_strain starts
its own line at zero; without summary.json a line is split where the axial strain falls back
towards zero. --data FILE.json also writes every plotted line as
{png: {"x": label, "lines": {label: [xs, ys]}}} (the test reads it back).
A plot whose columns are missing is skipped with a note on stderr naming the plot and the
columns; exit status 2 (nothing written) when no plot can be made, or with --strict when any
cannot, or when thermo.csv is missing or has no complete data row; 0 otherwise. Needs matplotlib
(Debian: python3-matplotlib); run with a python3 that lacks it, the script runs itself again
with /usr/bin/python3. Prints the files it wrote.
"""
import argparse
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from thermo_series import pyplot, read_phases, read_thermo, segment_lines, segments  # noqa: E402


# (png, required columns) of every lab plot, in the order they are made.
LAB_PLOTS = [
    ("q_vs_axial_strain.png", ["axial_strain", "deviator_stress"]),
    ("volumetric_vs_axial_strain.png", ["axial_strain", "strain_volumetric"]),
    ("p_q_path.png", ["mean_stress", "deviator_stress"]),
    ("e_log_p.png", ["mean_stress", "void_ratio"]),
    ("fabric_vs_axial_strain.png", ["axial_strain", "fabric_xx", "fabric_yy", "fabric_zz", "fabric_deviator"]),
]


def build_lab_plots(header, c, phases):
    """(plots, skipped): the lab plots a thermo table makes, as data (the layout of plot.py's
    build_plots), and {png: why} for each plot it cannot make (the columns it lacks, or no row
    with p > 0 for e_log_p.png)."""
    steps = c.get("step") or list(range(len(next(iter(c.values()), []))))
    ea = c.get("axial_strain")
    segs = segments(steps, phases, ea)
    plots, skipped = [], {}
    missing = {name: [h for h in need if h not in c] for name, need in LAB_PLOTS}
    for name, lack in missing.items():
        if lack:
            skipped[name] = "no column " + ", ".join(lack)

    def plot(name, title, xlabel, ylabel, lines, log_x=False):
        if name in skipped:
            return
        drawn = lines()
        plots.append({"name": name, "title": title, "x": xlabel, "y": ylabel, "lines": drawn, "legend": len(drawn) > 1,
                      "log_x": log_x})

    axial = "axial strain (compression +)"
    plot("q_vs_axial_strain.png", "Deviator stress", axial, "q (Pa)",
         lambda: segment_lines("deviator_stress", ea, c["deviator_stress"], segs))
    plot("volumetric_vs_axial_strain.png", "Volumetric strain", axial, "volumetric strain (compression +)",
         lambda: segment_lines("strain_volumetric", ea, c["strain_volumetric"], segs))
    plot("p_q_path.png", "Stress path", "p (Pa)", "q (Pa)",
         lambda: segment_lines("deviator_stress", c["mean_stress"], c["deviator_stress"], segs))
    if "e_log_p.png" not in skipped:
        pos = [(name, [i for i in rows if c["mean_stress"][i] > 0]) for name, rows in segs]
        pos = [(name, rows) for name, rows in pos if rows]
        if not pos:
            skipped["e_log_p.png"] = "no row with mean_stress > 0 (log axis)"
        plot("e_log_p.png", "Void ratio", "p (Pa, log scale)", "void ratio e",
             lambda: segment_lines("void_ratio", c["mean_stress"], c["void_ratio"], pos), log_x=True)

    def fabric_lines():
        lines = {}
        for h in ("fabric_xx", "fabric_yy", "fabric_zz", "fabric_deviator"):
            lines.update(segment_lines(h, ea, c[h], segs))
        return lines

    plot("fabric_vs_axial_strain.png", "Contact fabric", axial, "fabric", fabric_lines)
    return plots, skipped


def draw(plt, p, path):
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.set_title(p["title"])
    ax.set_xlabel(p["x"])
    ax.set_ylabel(p["y"])
    for label, (x, y) in p["lines"].items():
        ax.plot(x, y, label=label)
    if p["log_x"]:
        ax.set_xscale("log")
    if p["legend"]:
        ax.legend(fontsize="small")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description="lab-test PNG plots from kdem's thermo.csv")
    ap.add_argument("outdir", help="run output directory (or its thermo.csv)")
    ap.add_argument("--out", help="directory for the PNG files (default: OUTDIR/plots)")
    ap.add_argument("--data", help="also write the plotted lines to this JSON file")
    ap.add_argument("--strict", action="store_true", help="exit 2 unless every lab plot can be made")
    a = ap.parse_args(argv)
    thermo = a.outdir if a.outdir.endswith(".csv") else os.path.join(a.outdir, "thermo.csv")
    if not os.path.isfile(thermo):
        print(f"plot_lab.py: error: {thermo} not found", file=sys.stderr)
        return 2
    header, c = read_thermo(thermo)
    if not any(c.values()):
        print(f"plot_lab.py: error: {thermo} has no complete data row", file=sys.stderr)
        return 2
    plots, skipped = build_lab_plots(header, c, read_phases(thermo))
    fatal = not plots or (a.strict and skipped)
    for name, why in skipped.items():
        print(f"plot_lab.py: {'error' if fatal else 'note'}: {thermo}: cannot make {name}: {why}", file=sys.stderr)
    if fatal:
        if not plots:
            print(f"plot_lab.py: error: {thermo} has none of the lab-test columns a plot needs "
                  "(a scene with walls, a membrane or a periodic axis writes them; docs/output.md)", file=sys.stderr)
        return 2
    plt = pyplot(__file__)
    outdir = a.out or os.path.join(os.path.dirname(thermo) or ".", "plots")
    os.makedirs(outdir, exist_ok=True)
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
    return 0


if __name__ == "__main__":
    sys.exit(main())
