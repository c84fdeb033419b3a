#!/usr/bin/python3
"""Servo gain sweep: run scenes/walls/gain_sweep.toml with gain = "auto" and with fixed
gains G (speed cap 1 m/s) chosen as K G dt = x for several x (K = the walls' normal stiffness sum measured in the
auto run), and show tracking error and oscillation against K G dt. Instability is predicted at
K G dt = 2 (PHYSICS.md: e <- (1 - K G dt) e), overshoot above 1, lag below.

usage: python3 perf/servo_gain_sweep.py [--kdem build/drivers/kdem] [--out DIR] [--x 0.05,0.3,...]
writes DIR/gain_sweep.csv (x, gain, rms and max relative error, stopped_early) and
DIR/gain_sweep.png (stress vs time for good and bad gains, and the error against K G dt).
"""
import argparse
import csv
import math
import os
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
SCENE = os.path.join(HERE, "..", "scenes", "walls", "gain_sweep.toml")


def run(kdem, out, gain=None):
    cmd = [kdem, "run", SCENE, "--out", out, "--quiet"]
    if gain is not None:
        # A fixed gain gets a generous speed cap: with the scene's 0.05 m/s an unstable loop only
        # reaches a bang-bang limit cycle of +-K max_speed dt (~2 % here), which hides the bound.
        cmd += ["--set", f"phase[1].wall[0].servo.gain={gain!r}", "--set", "phase[1].wall[0].servo.max_speed=1.0"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode not in (0, 3):
        sys.exit(f"{' '.join(cmd)} failed ({r.returncode}):\n{r.stderr}")
    with open(os.path.join(out, "thermo.csv"), newline="") as f:
        rows = [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]
    return rows, r.returncode, r.stderr


def ramp_rows(rows, t0):
    return [r for r in rows if r["time"] > t0]


def errors(rows, t_from):
    e = []
    for r in rows:
        if r["time"] < t_from:
            continue
        for w in ("xlo", "xhi", "ylo", "yhi", "zlo", "zhi"):
            ft = r[w + "_target"]
            if ft > 0:
                e.append((r[w + "_force"] - ft) / ft)
    if not e:
        return float("inf"), float("inf")
    return math.sqrt(sum(x * x for x in e) / len(e)), max(abs(x) for x in e)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--kdem", default=os.path.join(HERE, "..", "build", "drivers", "kdem"))
    ap.add_argument("--out", default="out/servo_gain_sweep")
    ap.add_argument("--x", default="0.002,0.01,0.05,0.3,0.9,1.5,1.9,2.1,3.0")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    dt = 5.0e-6
    t_ramp = 6000 * dt
    auto_rows, _, _ = run(a.kdem, os.path.join(a.out, "auto"))
    ramp = ramp_rows(auto_rows, t_ramp + 0.01)
    K = sum(r["zhi_stiffness"] for r in ramp) / len(ramp)
    print(f"auto: mean K on zhi during the ramp {K:.4g} N/m")
    results = [("auto", 0.5, None, *errors(auto_rows, t_ramp + 0.01), 0, auto_rows)]
    for x in [float(v) for v in a.x.split(",")]:
        g = x / (K * dt)
        rows, rc, err = run(a.kdem, os.path.join(a.out, f"x{x:g}"), g)
        rms, mx = errors(rows, t_ramp + 0.01)
        results.append((f"{x:g}", x, g, rms, mx, rc, rows))
        print(f"K G dt = {x:<5g} G = {g:.4g} m/(N s): rms error {rms:.3g}, max {mx:.3g}" + (" (run stopped: numerical error)" if rc == 3 else ""))
    with open(os.path.join(a.out, "gain_sweep.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["kgdt", "gain", "rms_rel_error", "max_rel_error", "numerical_error"])
        for name, x, g, rms, mx, rc, _ in results:
            w.writerow([name if g is None else x, "auto" if g is None else g, rms, mx, int(rc == 3)])
    fig, ax = plt.subplots(1, 2, figsize=(13, 4.8))
    for name, x, g, rms, mx, rc, rows in results:
        if name not in ("auto", "0.002", "0.01", "1.9", "2.1"):
            continue
        rr = [r for r in rows if r["time"] >= t_ramp]
        lbl = "gain auto (alpha 0.5)" if g is None else f"K G dt = {name}"
        ax[0].plot([r["time"] - t_ramp for r in rr], [r["zhi_stress"] / 1e3 for r in rr], label=lbl, lw=1)
    rr = [r for r in auto_rows if r["time"] >= t_ramp]
    ax[0].plot([r["time"] - t_ramp for r in rr], [(2e3 + 200e3 * (r["time"] - t_ramp)) / 1e3 for r in rr], "k--",
               lw=0.8, label="target 2 kPa + 200 kPa/s")
    ax[0].set_ylim(0, 35)
    ax[0].set_xlabel("time in the ramp (s)")
    ax[0].set_ylabel("top wall stress (kPa)")
    ax[0].set_title("stress control: good and bad gains")
    ax[0].legend(fontsize=8)
    ax[0].grid(alpha=0.3)
    xs = [x for name, x, g, *_ in results if g is not None]
    ax[1].semilogy(xs, [max(r[3], 1e-6) for r in results if r[2] is not None], "o-", label="rms |F - F_T| / F_T")
    ax[1].semilogy(xs, [max(min(r[4], 1e3), 1e-6) for r in results if r[2] is not None], "s--", label="max")
    ax[1].axvline(2.0, color="r", lw=0.8, label="predicted bound K G dt = 2")
    ax[1].axvline(1.0, color="orange", lw=0.8, ls=":", label="overshoot above 1")
    ax[1].set_xlabel("K G dt (K from the auto run)")
    ax[1].set_ylabel("relative force error after the transient")
    ax[1].set_title("tracking error vs K G dt")
    ax[1].legend(fontsize=8)
    ax[1].grid(alpha=0.3, which="both")
    fig.tight_layout()
    png = os.path.join(a.out, "gain_sweep.png")
    fig.savefig(png, dpi=120)
    print(f"wrote {png} and {os.path.join(a.out, 'gain_sweep.csv')}")


if __name__ == "__main__":
    main()
