#!/usr/bin/python3
"""Plot perf/error_vs_runtime CSV output: relative error of peak force, peak overlap and contact
duration against wall seconds (and against dt / Rayleigh time), one line per case.

    build/perf/error_vs_runtime --csv error_vs_runtime.csv
    perf/plot_error_vs_runtime.py error_vs_runtime.csv   (Debian python3-matplotlib: /usr/bin/python3) [-o error_vs_runtime.png]
"""
import argparse
import csv
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

METRICS = [("err_force", "peak force"), ("err_overlap", "peak overlap"),
           ("err_duration", "contact duration")]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("csv")
    ap.add_argument("-o", "--output", default="error_vs_runtime.png")
    args = ap.parse_args()

    rows = defaultdict(list)
    with open(args.csv, newline="") as f:
        for r in csv.DictReader(f):
            rows[r["case"]].append(r)

    fig, axes = plt.subplots(2, 3, figsize=(14, 8), constrained_layout=True)
    floor = 1e-9  # errors below this are shown at the floor (log axis)
    for col, (key, label) in enumerate(METRICS):
        for case, rs in rows.items():
            wall = [float(r["wall_seconds"]) for r in rs]
            dtr = [float(r["dt_over_rayleigh"]) for r in rs]
            err = [max(float(r[key]), floor) for r in rs]
            axes[0, col].loglog(wall, err, "o-", label=case)
            axes[1, col].loglog(dtr, err, "o-", label=case)
        axes[0, col].set_title(f"{label}: relative error vs run time")
        axes[0, col].set_xlabel("wall seconds (two-grain run)")
        axes[1, col].set_title(f"{label}: relative error vs time step")
        axes[1, col].set_xlabel("dt / Rayleigh time")
        for row in range(2):
            ax = axes[row, col]
            ax.set_ylabel("relative error")
            ax.axhline(5e-3, color="grey", ls="--", lw=0.8)
            ax.grid(True, which="both", alpha=0.3)
        axes[1, col].axvline(0.2, color="red", ls=":", lw=0.8)
    axes[0, 0].legend()
    fig.suptitle("kdem hertz-mindlin impacts: error against run time "
                 "(dashed: 0.5 %; dotted: dt = 0.2 T_R)")
    fig.savefig(args.output, dpi=110)
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
