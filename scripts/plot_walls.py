#!/usr/bin/python3
"""Plot a wall run's thermo.csv (kdem): mean wall stress vs time and vs volumetric strain (one
line per [[phase]], from summary.json beside thermo.csv, so that reset_strain never draws a line
back to zero), and every wall's stress with its servo target.

usage: scripts/plot_walls.py OUT/thermo.csv [--out walls.png] [--from-time T] [--data FILE.json]

Needs matplotlib (Debian: python3-matplotlib): run with a python3 that lacks it, the script runs
itself again with /usr/bin/python3.
"""
import argparse
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from thermo_series import pyplot, read_phases, read_thermo, segment_lines, segments, wall_names  # noqa: E402


def build_panels(header, c, phases, from_time=None):
    """The three panels as data: [{"title", "x", "y", "lines": {label: [xs, ys]}, "dashed":
    {label: wall}}]: stresses in kPa, strain in %. Walls are the W with W_position and W_stress
    columns (the sample's mean_stress is not a wall); a servo wall's dashed line is its target
    force over its current face area (W_force / W_stress)."""
    keep = [i for i, t in enumerate(c["time"]) if from_time is None or t >= from_time]
    sel = {k: [v[i] for i in keep] for k, v in c.items()}
    t = sel["time"]
    kpa = [s / 1e3 for s in sel["mean_wall_stress"]]
    mean = {"title": "mean wall stress vs time", "x": "time (s)", "y": "stress (kPa)",
            "lines": {"mean wall stress": [t, kpa]}, "dashed": {}}
    ev = [e * 100 for e in sel["volumetric_strain"]]
    segs = segments(sel["step"], phases, sel["volumetric_strain"])
    strain = {"title": "mean wall stress vs volumetric strain", "x": "volumetric strain (%)",
              "y": "mean wall stress (kPa)", "lines": segment_lines("mean wall stress", ev, kpa, segs), "dashed": {}}
    walls = {"title": "walls", "x": "time (s)", "y": "wall stress (kPa); dashed: servo target", "lines": {},
             "dashed": {}}
    for w in wall_names(header):
        walls["lines"][w] = [t, [s / 1e3 for s in sel[w + "_stress"]]]
        tgt = sel.get(w + "_target")
        if tgt and any(x != 0 for x in tgt):
            target = [x / (f / s) / 1e3 if s != 0 and f != 0 else float("nan")
                      for x, f, s in zip(tgt, sel[w + "_force"], sel[w + "_stress"])]
            walls["lines"][w + " target"] = [t, target]
            walls["dashed"][w + " target"] = w
    return [mean, strain, walls]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("thermo")
    ap.add_argument("--out", default=None, help="image file (default: walls.png next to thermo.csv)")
    ap.add_argument("--from-time", type=float, default=None, help="only rows from this time on")
    ap.add_argument("--data", help="also write the plotted lines to this JSON file")
    a = ap.parse_args(argv)
    if not os.path.isfile(a.thermo):
        print(f"plot_walls.py: error: {a.thermo} not found", file=sys.stderr)
        return 2
    header, c = read_thermo(a.thermo)
    if "mean_wall_stress" not in c:
        print(f"plot_walls.py: error: {a.thermo}: no wall columns (mean_wall_stress)", file=sys.stderr)
        return 2
    plt = pyplot(__file__)
    panels = build_panels(header, c, read_phases(a.thermo), a.from_time)
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    for ax, p in zip(axes, panels):
        colours = {}
        for label, (x, y) in p["lines"].items():
            if label in p["dashed"]:
                ax.plot(x, y, "--", color=colours.get(p["dashed"][label]), lw=0.8)
            else:
                colours[label] = ax.plot(x, y, label=label)[0].get_color()
        ax.set_xlabel(p["x"])
        ax.set_ylabel(p["y"])
        ax.set_title(p["title"])
        ax.grid(alpha=0.3)
        if len(colours) > 1:
            ax.legend(fontsize=8)
    fig.tight_layout()
    out = a.out or os.path.join(os.path.dirname(a.thermo) or ".", "walls.png")
    fig.savefig(out, dpi=120)
    if a.data:
        with open(a.data, "w") as f:
            json.dump({p["title"]: p["lines"] for p in panels}, f, allow_nan=True)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
