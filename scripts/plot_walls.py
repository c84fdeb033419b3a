#!/usr/bin/python3
"""Plot a wall run's thermo.csv (kdem): mean wall stress vs time and vs volumetric strain, and
every wall's stress with its servo target.

usage: python3 scripts/plot_walls.py OUT/thermo.csv [--out walls.png] [--from-time T]
"""
import argparse
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"{path}: no rows")
    cols = {k: [float(r[k]) for r in rows] for k in rows[0]}
    return cols


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("thermo")
    ap.add_argument("--out", default=None, help="image file (default: next to thermo.csv, walls.png)")
    ap.add_argument("--from-time", type=float, default=None, help="only rows from this time on")
    a = ap.parse_args()
    c = read(a.thermo)
    if "mean_wall_stress" not in c:
        sys.exit(f"{a.thermo}: no wall columns (mean_wall_stress)")
    keep = [i for i, t in enumerate(c["time"]) if a.from_time is None or t >= a.from_time]
    sel = {k: [v[i] for i in keep] for k, v in c.items()}
    walls = [k[: -len("_stress")] for k in c if k.endswith("_stress") and k != "mean_wall_stress"]
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.5))
    t = sel["time"]
    ax[0].plot(t, [s / 1e3 for s in sel["mean_wall_stress"]], "k-", label="mean wall stress")
    ax[0].set_xlabel("time (s)")
    ax[0].set_ylabel("stress (kPa)")
    ax[0].set_title("mean wall stress vs time")
    ax[0].grid(alpha=0.3)
    # From the last reset of the strain reference on ([[phase]] reset_strain: the strain drops back).
    ev = sel["volumetric_strain"]
    start = 0
    for i in range(1, len(ev)):
        if ev[i] < ev[i - 1] - 1e-3:
            start = i
    ax[1].plot([e * 100 for e in ev[start:]], [s / 1e3 for s in sel["mean_wall_stress"][start:]], "b-")
    ax[1].set_xlabel("volumetric strain (%)")
    ax[1].set_ylabel("mean wall stress (kPa)")
    ax[1].set_title("mean wall stress vs volumetric strain")
    ax[1].grid(alpha=0.3)
    for w in walls:
        line, = ax[2].plot(t, [s / 1e3 for s in sel[w + "_stress"]], label=w)
        tgt = sel.get(w + "_target")
        area = None
        if tgt and any(x != 0 for x in tgt):
            # target is a force; show it as a stress with the wall's current face area
            area = [f / s if s != 0 else float("nan") for f, s in zip(sel[w + "_force"], sel[w + "_stress"])]
            ax[2].plot(t, [x / ar / 1e3 if ar and ar == ar else float("nan") for x, ar in zip(tgt, area)], "--",
                       color=line.get_color(), lw=0.8)
    ax[2].set_xlabel("time (s)")
    ax[2].set_ylabel("wall stress (kPa); dashed: servo target")
    ax[2].set_title("walls")
    ax[2].legend(fontsize=8)
    ax[2].grid(alpha=0.3)
    fig.tight_layout()
    out = a.out or a.thermo.rsplit("/", 1)[0] + "/walls.png" if "/" in a.thermo else "walls.png"
    if a.out:
        out = a.out
    fig.savefig(out, dpi=120)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
