#!/usr/bin/python3
"""Plot perf/wave_convergence.py's JSON: the shear-wave speed's error against CPU time, for the
time-step sweep and for the pulse-length sweep, one line per picking method.

    perf/wave_convergence.py build/drivers/kdem scripts/wave_analysis.py WORK --json sweep.json
    perf/plot_wave_convergence.py sweep.json [-o waves_convergence.png]   (Debian python3-matplotlib: /usr/bin/python3)
"""
import argparse
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

METHODS = [("first_arrival", "first arrival", "o"), ("peak_to_peak", "peak to peak", "s"),
           ("cross_correlation", "cross-correlation", "^")]


def load(path):
    try:
        with open(path) as f:
            rows = json.load(f)["rows"]
        for r in rows:
            for key in ("dt_factor", "pulse_layers", "cpu_s", "error"):
                if key not in r:
                    raise KeyError(key)
        return rows
    except (OSError, ValueError, KeyError, TypeError) as e:
        sys.exit(f"plot_wave_convergence.py: {path}: not a wave_convergence.py result ({e})")


def sweeps(rows):
    """The time-step sweep (the pulse length most rows share) and the pulse-length sweep (the dt
    most rows share), each sorted along its varied parameter."""
    def most(key):
        values = [r[key] for r in rows]
        return max(set(values), key=values.count)
    pulse, dt = most("pulse_layers"), most("dt_factor")
    by_dt = sorted((r for r in rows if r["pulse_layers"] == pulse), key=lambda r: r["dt_factor"])
    by_pulse = sorted((r for r in rows if r["dt_factor"] == dt), key=lambda r: r["pulse_layers"])
    return (by_dt, pulse), (by_pulse, dt)


def panel(ax, rows, label_of, title):
    floor = 1e-6  # |error| below 1e-4 % is drawn at the floor of the log axis
    for key, name, marker in METHODS:
        cpu = [r["cpu_s"] for r in rows]
        err = [max(abs(r["error"][key]) * 100, floor * 100) for r in rows]
        ax.loglog(cpu, err, marker=marker, label=name)
    for r in rows:
        ax.annotate(label_of(r), (r["cpu_s"], max(abs(r["error"]["peak_to_peak"]) * 100, floor * 100)),
                    textcoords="offset points", xytext=(4, 4), fontsize=7)
    ax.set_xlabel("CPU time of the run (s, one thread)")
    ax.set_ylabel("|error of Vs| (%)")
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("json")
    ap.add_argument("-o", "--output", default="waves_convergence.png")
    args = ap.parse_args()
    (by_dt, pulse), (by_pulse, dt) = sweeps(load(args.json))
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    panel(axes[0], by_dt, lambda r: f"dt {r['dt_factor']:g}", f"time step (pulse {pulse} layers)")
    panel(axes[1], by_pulse, lambda r: f"{r['pulse_layers']} d", f"pulse length (dt {dt:g} sqrt(m/k_n))")
    fig.suptitle("SC Hertzian lattice, shear wave: error against run time", fontsize=11)
    fig.tight_layout()
    fig.savefig(args.output, dpi=110)
    print(f"plot_wave_convergence.py: wrote {args.output}")


if __name__ == "__main__":
    main()
