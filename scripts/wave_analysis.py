#!/usr/bin/python3
"""Wave travel time, velocity and small-strain modulus from a kdem run's signals.csv (docs/waves.md).

usage: scripts/wave_analysis.py OUTDIR --source NAME --receiver NAME --component C
                                (--distance D | --distance-from SCENE)
                                [--density RHO | --grain-density RHO_S] [--wave shear|compression]
                                [--phase NAME] [--t-end T] [--threshold F] [--png FILE] [--json FILE]

OUTDIR is a run's output directory (the one holding signals.csv) or signals.csv itself. The
signals are the columns SOURCE_C and RECEIVER_C (C one of vx vy vz ux uy uz fx fy fz; docs/output.md
"Signals"), each less its value at the first row of the window. The window is the whole file, or
with --phase the steps of that [[phase]] (from summary.json beside signals.csv), cut at --t-end
(s after the window's start) when given; times are reported from the window's start.

D (m) is the distance the wave travels from the source to the receiver: the tip-to-tip distance
of a bender-element test. With source and receiver groups that are layers of grains across the
sample, it is the distance between the planes of their centres along the propagation axis (the
wave leaves the driven grains' centres and is recorded at the receivers'). --distance gives it;
--distance-from SCENE computes it as the distance between the centroids of the two groups'
grains (their ids from SCENE's [[group]]s) in the frame of OUTDIR/series.h5 nearest in time to
the window's start (positions as written: wrapped into the box on periodic axes). Needs h5py.

The travel time t by three methods, each with an error estimate e:
  first arrival   the first time each signal reaches F times its largest magnitude (F = --threshold,
                  default 0.1; linear between samples), receiver less source. e = dt/2 (the
                  sampling interval) plus the threshold sensitivity: the largest change of t when
                  F is halved or doubled.
  peak to peak    the source's largest-magnitude sample to the receiver's first local extremum of
                  the same sign reaching half the receiver's largest magnitude, each refined by a
                  parabola through the sample and its neighbours. e = dt/2.
  cross-corr.     the lag in [0, window] maximising sum_t s(t) r(t + lag), refined by a parabola
                  through the largest lag and its neighbours. e = dt/2 times the fraction of a
                  sample the parabolic and the Gaussian (log-parabola) refinements disagree by,
                  at least dt/100.
The velocity V = D / t (error V e / t), and the modulus rho V^2: G0 for --wave shear (default),
M for --wave compression (error 2 rho V^2 e / t). rho (kg/m^3) is --density, or
--grain-density RHO_S times (1 - porosity) from thermo.csv beside signals.csv (its row nearest
the window's start; porosity: docs/output.md "Lab-test columns"); without either, the moduli
are not reported.

Prints the report; --json FILE also writes every figure, --png FILE (default
OUTDIR/wave_<source>_<receiver>.png) the normalised source and receiver signals with the picked
arrivals. Exit status 2 with a message naming the file, receiver or column when signals.csv,
summary.json, thermo.csv, series.h5 or the scene is missing or lacks what is asked; 0 otherwise. Needs numpy and
matplotlib (Debian: python3-numpy, python3-matplotlib).
"""
import argparse
import csv
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from thermo_series import pyplot, read_phases, read_thermo  # noqa: E402

COMPONENTS = ["vx", "vy", "vz", "ux", "uy", "uz", "fx", "fy", "fz"]


class InputError(Exception):
    """Bad input: the message names the file, receiver or column; exit status 2."""


def read_signals(path):
    """(header, rows as an (n, columns) numpy array) of signals.csv; a row cut short is skipped."""
    import numpy as np
    if not os.path.isfile(path):
        raise InputError(f"{path} not found (a scene with [output] receivers writes it; docs/output.md)")
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows or rows[0][:2] != ["step", "time"]:
        raise InputError(f"{path} is not a signals.csv (its header must start with step,time)")
    header = rows[0]
    data = [[float(v) for v in r] for r in rows[1:] if len(r) == len(header)]
    if len(data) < 3:
        raise InputError(f"{path} has {len(data)} complete data rows; at least 3 are needed")
    return header, np.array(data)


def receivers_of(header):
    """The receiver names of a signals.csv header, in order."""
    names = []
    for h in header[2:]:
        name = h.rsplit("_", 1)[0]
        if name not in names:
            names.append(name)
    return names


def column(path, header, table, receiver, component):
    """The column RECEIVER_COMPONENT of the table."""
    if receiver not in receivers_of(header):
        raise InputError(f"{path}: unknown receiver '{receiver}'; receivers: {', '.join(receivers_of(header))}")
    name = receiver + "_" + component
    if name not in header:
        raise InputError(f"{path}: no column {name}")
    return table[:, header.index(name)]


def window(path, table, phase, t_end):
    """The row indices of the analysis window (a numpy index array)."""
    import numpy as np
    steps, time = table[:, 0], table[:, 1]
    keep = np.ones(len(steps), dtype=bool)
    if phase is not None:
        phases = read_phases(os.path.join(os.path.dirname(path), "thermo.csv"))
        match = [p for p in phases if p[0] == phase]
        if not match:
            summary = os.path.join(os.path.dirname(path) or ".", "summary.json")
            known = ", ".join(p[0] for p in phases) or "none"
            raise InputError(f"{summary}: no [[phase]] named '{phase}' (phases: {known})")
        _, start, end = match[0]
        keep &= (steps >= start) & (steps <= end)
    idx = np.nonzero(keep)[0]
    if t_end is not None and len(idx):
        idx = idx[time[idx] - time[idx[0]] <= t_end]
    if len(idx) < 3:
        raise InputError(f"{path}: the analysis window holds {len(idx)} rows; at least 3 are needed")
    return idx


def crossing(t, x, level):
    """The first time |x| reaches level (linear between samples); None when it never does."""
    a = abs(x)
    for k in range(len(a)):
        if a[k] >= level:
            if k == 0:
                return float(t[0])
            return float(t[k - 1] + (level - a[k - 1]) / (a[k] - a[k - 1]) * (t[k] - t[k - 1]))
    return None


def first_arrival(t, s, r, frac):
    """Travel time by the first crossing of frac times each signal's peak magnitude."""
    ts, tr = crossing(t, s, frac * abs(s).max()), crossing(t, r, frac * abs(r).max())
    return None if ts is None or tr is None else tr - ts


def parabola(y, i):
    """The sub-sample offset (in samples, within +-1/2) of the extremum of a parabola through
    y[i-1], y[i], y[i+1]; 0 at either end or when the three are collinear."""
    if i <= 0 or i >= len(y) - 1:
        return 0.0
    a, b, c = y[i - 1], y[i], y[i + 1]
    den = a - 2 * b + c
    return 0.0 if den == 0 else max(-0.5, min(0.5, 0.5 * (a - c) / den))


def gaussian(y, i):
    """As parabola() on log(y) (a Gaussian peak); None when a value is not positive."""
    if i <= 0 or i >= len(y) - 1 or min(y[i - 1], y[i], y[i + 1]) <= 0:
        return None
    return parabola([math.log(y[i - 1]), math.log(y[i]), math.log(y[i + 1])], 1)


def peak_to_peak(t, s, r):
    """(travel time, source peak time, receiver peak time) from the source's largest-magnitude
    sample to the receiver's first major peak of the same sign."""
    dt = t[1] - t[0]
    i = int(abs(s).argmax())
    sign = 1.0 if s[i] > 0 else -1.0
    t_s = t[i] + parabola(sign * s, i) * dt
    rr = sign * r
    top = rr.max()
    if top <= 0:
        return None, t_s, None
    for k in range(1, len(rr) - 1):
        if rr[k] >= 0.5 * top and rr[k] >= rr[k - 1] and rr[k] >= rr[k + 1]:
            t_r = t[k] + parabola(rr, k) * dt
            return t_r - t_s, t_s, t_r
    k = int(rr.argmax())
    t_r = t[k] + parabola(rr, k) * dt
    return t_r - t_s, t_s, t_r


def cross_correlation(t, s, r):
    """(lag, error) maximising sum s(t) r(t + lag) over lags >= 0."""
    import numpy as np
    n = len(s)
    dt = t[1] - t[0]
    nfft = 1 << (2 * n - 1).bit_length()  # zero-padded: no wrap-around for lags 0 .. n - 1
    xc = np.fft.irfft(np.fft.rfft(r, nfft) * np.conj(np.fft.rfft(s, nfft)), nfft)[:n]  # sum_j r[j + k] s[j]
    k = int(xc.argmax())
    off = parabola(xc, k)
    g = gaussian(xc, k)
    disagree = abs(off - g) if g is not None else 0.5
    return (k + off) * dt, max(disagree * dt / 2 + dt / 100, dt / 100)


def bulk_density(path, t0, grain_density):
    """rho = grain_density (1 - porosity) from thermo.csv beside signals.csv, at its row nearest
    time t0."""
    thermo = os.path.join(os.path.dirname(path) or ".", "thermo.csv")
    if not os.path.isfile(thermo):
        raise InputError(f"{thermo} not found (--grain-density reads its porosity column; give --density instead)")
    header, c = read_thermo(thermo)
    for need in ("time", "porosity"):
        if need not in c:
            raise InputError(f"{thermo}: no column {need} (a scene with walls, a membrane or a periodic axis "
                             "writes porosity; give --density instead)")
    if not c["time"]:
        raise InputError(f"{thermo} has no complete data row")
    k = min(range(len(c["time"])), key=lambda i: abs(c["time"][i] - t0))
    return grain_density * (1.0 - c["porosity"][k]), c["porosity"][k]


def centroid_distance(path, scene, source, receiver, t0):
    """(distance, frame step): the distance between the centroids of the grains of the [[group]]s
    `source` and `receiver` of `scene`, in the frame of series.h5 beside `path` nearest time t0."""
    import numpy as np
    import tomllib
    try:
        with open(scene, "rb") as f:
            groups = {g.get("name"): g.get("ids", []) for g in tomllib.load(f).get("group", [])}
    except OSError as e:
        raise InputError(f"{scene}: cannot read ({e.strerror})")
    except tomllib.TOMLDecodeError as e:
        raise InputError(f"{scene}: not a TOML file ({e})")
    for name in (source, receiver):
        if name not in groups:
            raise InputError(f"{scene}: no [[group]] named '{name}' (groups: {', '.join(groups) or 'none'})")
    series = os.path.join(os.path.dirname(path) or ".", "series.h5")
    if not os.path.isfile(series):
        raise InputError(f"{series} not found (--distance-from reads the grains' positions from it: "
                         "[output] series_every with the fields tag and position)")
    import h5py
    with h5py.File(series, "r") as f:
        frames = list(f["frames"].values())
        if not frames:
            raise InputError(f"{series} has no frame")
        frame = min(frames, key=lambda fr: abs(float(fr.attrs["time"]) - t0))
        for need in ("tag", "position"):
            if need not in frame:
                raise InputError(f"{series}: no field {need} (series_fields must name tag and position)")
        tags, x = frame["tag"][:], frame["position"][:]
        step = int(frame.attrs["step"])
    centres = []
    for name in (source, receiver):
        pick = np.isin(tags, np.array(groups[name], dtype=tags.dtype))
        if not pick.any():
            raise InputError(f"{series}: frame {step} holds no grain of the group '{name}'")
        centres.append(x[pick].mean(axis=0))
    return float(np.linalg.norm(centres[1] - centres[0])), step


def analyse(a):
    """Every figure of the report, as a dict."""
    import numpy as np
    path = a.outdir if a.outdir.endswith(".csv") else os.path.join(a.outdir, "signals.csv")
    header, table = read_signals(path)
    if a.component not in COMPONENTS:
        raise InputError(f"--component {a.component}: not one of {' '.join(COMPONENTS)}")
    s_all = column(path, header, table, a.source, a.component)
    r_all = column(path, header, table, a.receiver, a.component)
    idx = window(path, table, a.phase, a.t_end)
    time = table[idx, 1]
    t = time - time[0]
    if np.any(np.diff(t) <= 0) or np.ptp(np.diff(t)) > 1e-6 * (t[1] - t[0]):
        raise InputError(f"{path}: the window's rows are not evenly spaced in time (one dt and receivers_every)")
    s, r = s_all[idx] - s_all[idx[0]], r_all[idx] - r_all[idx[0]]
    if not abs(s).max() > 0 or not abs(r).max() > 0:
        which = a.source if not abs(s).max() > 0 else a.receiver
        raise InputError(f"{path}: {which}_{a.component} does not change in the window: no signal")
    dt = float(t[1] - t[0])
    if a.distance is None:
        a.distance, frame = centroid_distance(path, a.distance_from, a.source, a.receiver, float(time[0]))
    else:
        frame = None
    out = {"signals": path, "source": a.source, "receiver": a.receiver, "component": a.component,
           "distance": a.distance, "distance_frame": frame, "wave": a.wave, "window_start_time": float(time[0]),
           "sampling_interval": dt, "threshold": a.threshold, "methods": {}}

    fa = first_arrival(t, s, r, a.threshold)
    if fa is not None:
        alt = [first_arrival(t, s, r, f) for f in (a.threshold / 2, min(2 * a.threshold, 0.9))]
        sens = max(abs(x - fa) for x in alt if x is not None) if any(x is not None for x in alt) else 0.0
        out["methods"]["first_arrival"] = {"travel_time": fa, "error": dt / 2 + sens}
    pp, t_s, t_r = peak_to_peak(t, s, r)
    if pp is not None:
        out["methods"]["peak_to_peak"] = {"travel_time": pp, "error": dt / 2, "source_peak": t_s,
                                          "receiver_peak": t_r}
    xc, xe = cross_correlation(t, s, r)
    out["methods"]["cross_correlation"] = {"travel_time": xc, "error": xe}

    rho = a.density
    if rho is None and a.grain_density is not None:
        rho, n = bulk_density(path, float(time[0]), a.grain_density)
        out["porosity"] = n
    out["density"] = rho
    modulus = "G0" if a.wave == "shear" else "M"
    for m in out["methods"].values():
        tt, e = m["travel_time"], m["error"]
        if tt > 0:
            m["velocity"] = a.distance / tt
            m["velocity_error"] = m["velocity"] * e / tt
            if rho is not None:
                m[modulus] = rho * m["velocity"] ** 2
                m[modulus + "_error"] = 2 * m[modulus] * e / tt
    out["modulus"] = modulus
    out["_plot"] = (t, s, r)
    return out


def report(out):
    """The report's lines."""
    frame = out["distance_frame"]
    lines = [f"signals: {out['signals']}  source {out['source']}, receiver {out['receiver']}, "
             f"component {out['component']}, {out['wave']} wave",
             f"distance {out['distance']:.6g} m"
             + (f" (group centroids, series.h5 frame {frame})" if frame is not None else "")
             + f", sampling interval {out['sampling_interval']:.6g} s, "
             f"window from t = {out['window_start_time']:.6g} s"]
    if out["density"] is not None:
        extra = f" (porosity {out['porosity']:.4f})" if "porosity" in out else ""
        lines.append(f"bulk density {out['density']:.6g} kg/m^3{extra}")
    names = {"first_arrival": f"first arrival ({out['threshold']:g} of peak)", "peak_to_peak": "peak to peak",
             "cross_correlation": "cross-correlation"}
    mod = out["modulus"]
    for key, m in out["methods"].items():
        line = f"{names[key]:26s} t = {m['travel_time']:.6g} +- {m['error']:.2g} s"
        if "velocity" in m:
            line += f"  V = {m['velocity']:.6g} +- {m['velocity_error']:.2g} m/s"
        if mod in m:
            line += f"  {mod} = {m[mod]:.6g} +- {m[mod + '_error']:.2g} Pa"
        lines.append(line)
    return lines


def draw(plt, out, path):
    """The normalised source and receiver signals with the picked arrivals."""
    t, s, r = out["_plot"]
    ms = 1e3
    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    ax.set_title(f"{out['wave'].capitalize()} wave: {out['source']} to {out['receiver']} ({out['component']})")
    ax.plot(t * ms, s / abs(s).max(), color="tab:blue", label=f"input: {out['source']}")
    ax.plot(t * ms, r / abs(r).max(), color="tab:red", label=f"received: {out['receiver']}")
    m = out["methods"]
    if "cross_correlation" in m:
        lag = m["cross_correlation"]["travel_time"]
        ax.plot((t + lag) * ms, s / abs(s).max(), color="tab:blue", linestyle=":", alpha=0.7,
                label=f"input delayed by cross-correlation ({lag * ms:.4g} ms)")
    if "first_arrival" in m:
        f = out["threshold"]
        for x, c in ((s, "tab:blue"), (r, "tab:red")):
            tc = crossing(t, x, f * abs(x).max())
            if tc is not None:
                ax.axvline(tc * ms, color=c, linestyle="--", linewidth=0.8)
        ax.plot([], [], color="grey", linestyle="--", linewidth=0.8, label=f"first arrival ({f:g} of peak)")
    if "peak_to_peak" in m:
        p = m["peak_to_peak"]
        ax.plot([p["source_peak"] * ms, p["receiver_peak"] * ms], [1.05, 1.05], color="black", marker="v",
                linestyle="-", linewidth=0.8, label=f"peak to peak ({p['travel_time'] * ms:.4g} ms)")
    ax.axhline(0, color="grey", linewidth=0.5)
    ax.set_xlabel("time from the window's start (ms)")
    ax.set_ylabel("signal / its largest magnitude")
    ax.set_xlim(0, t[-1] * ms)
    ax.legend(fontsize="small", loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description="wave travel time, velocity and modulus from kdem's signals.csv")
    ap.add_argument("outdir", help="run output directory (or its signals.csv)")
    ap.add_argument("--source", required=True, help="the source receiver's name (a [[group]] in [output] receivers)")
    ap.add_argument("--receiver", required=True, help="the receiving receiver's name")
    ap.add_argument("--component", required=True, help="signal component: " + " ".join(COMPONENTS))
    dist = ap.add_mutually_exclusive_group(required=True)
    dist.add_argument("--distance", type=float, help="source-receiver distance, tip to tip (m)")
    dist.add_argument("--distance-from", metavar="SCENE",
                      help="the distance between the two groups' centroids: ids from SCENE, positions from series.h5")
    ap.add_argument("--density", type=float, help="bulk density rho (kg/m^3)")
    ap.add_argument("--grain-density", type=float, help="grain density; rho = it times (1 - porosity of thermo.csv)")
    ap.add_argument("--wave", choices=["shear", "compression"], default="shear", help="G0 (shear) or M (compression)")
    ap.add_argument("--phase", help="analyse the steps of this [[phase]] only")
    ap.add_argument("--t-end", type=float, help="end of the window (s after its start)")
    ap.add_argument("--threshold", type=float, default=0.1, help="first-arrival fraction of the peak (default 0.1)")
    ap.add_argument("--png", help="plot file (default OUTDIR/wave_<source>_<receiver>.png)")
    ap.add_argument("--json", help="also write the figures to this JSON file")
    a = ap.parse_args(argv)
    if a.distance is not None and not a.distance > 0:
        print(f"wave_analysis.py: error: --distance {a.distance}: must be > 0 (m)", file=sys.stderr)
        return 2
    if not 0 < a.threshold < 1:
        print(f"wave_analysis.py: error: --threshold {a.threshold}: must be in (0, 1)", file=sys.stderr)
        return 2
    for key in ("density", "grain_density"):
        v = getattr(a, key)
        if v is not None and not v > 0:
            print(f"wave_analysis.py: error: --{key.replace('_', '-')} {v}: must be > 0 (kg/m^3)", file=sys.stderr)
            return 2
    try:
        out = analyse(a)
    except InputError as e:
        print(f"wave_analysis.py: error: {e}", file=sys.stderr)
        return 2
    for line in report(out):
        print(line)
    plt = pyplot(__file__)
    base = a.outdir if not a.outdir.endswith(".csv") else (os.path.dirname(a.outdir) or ".")
    png = a.png or os.path.join(base, f"wave_{a.source}_{a.receiver}.png")
    draw(plt, out, png)
    print(png)
    if a.json:
        data = {k: v for k, v in out.items() if not k.startswith("_")}
        data["png"] = png
        with open(a.json, "w") as f:
            json.dump(data, f, indent=1)
        print(a.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
