#!/usr/bin/env python3
"""Plot the membrane update_every sweep (perf/membrane_bench.cpp `sweep` CSV).

usage: plot_membrane_sweep.py SWEEP.csv OUT.png
Left: rms and max relative error of the applied confining force (stale faces vs a fresh
tessellation of the same state) against update_every; right: run time per step.
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    rows = list(csv.DictReader(open(sys.argv[1])))
    k = [int(r["update_every"]) for r in rows]
    rms = [float(r["rms_rel_force_error"]) for r in rows]
    mx = [float(r["max_rel_force_error"]) for r in rows]
    key = "cpu_seconds_per_step" if rows and "cpu_seconds_per_step" in rows[0] else "seconds_per_step"
    t = [float(r[key]) * 1e3 for r in rows]
    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.6))
    # update_every = 1 is exact (error 0): log axes show k > 1 only.
    pos = [i for i in range(len(k)) if rms[i] > 0]
    a.loglog([k[i] for i in pos], [rms[i] for i in pos], "o-", label="rms over the run")
    a.loglog([k[i] for i in pos], [mx[i] for i in pos], "s--", label="max over the run")
    if len(pos) < len(k):
        a.set_title("update_every = 1: exact (0)", fontsize=9)
    a.set_xlabel("update_every")
    a.set_ylabel("relative error of the confining force")
    a.grid(True, which="both", alpha=0.3)
    a.legend()
    b.semilogx(k, t, "o-")
    b.set_xlabel("update_every")
    b.set_ylabel("CPU ms per step (1 thread)" if key.startswith("cpu") else "ms per step")
    b.grid(True, which="both", alpha=0.3)
    n = rows[0]["grains"] if rows else "?"
    fig.suptitle(f"membrane update_every sweep ({n} grains, loose block compacting at 100 kPa)")
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=120)


if __name__ == "__main__":
    main()
