"""The data series of scripts/plot.py and scripts/plot_walls.py, from a kdem run's thermo.csv and
the phases in the summary.json beside it (docs/output.md "Plots"). No matplotlib here: tests
import this module with any python3; pyplot() loads matplotlib for the scripts.
"""
import csv
import json
import math
import os
import sys

# Debian's python3, for which scripts/setup.sh installs python3-matplotlib.
DEBIAN_PYTHON = "/usr/bin/python3"


def pyplot(script):
    """matplotlib.pyplot with the Agg backend. When this python3 has no matplotlib (a pyenv or
    venv python3 first on PATH), runs `script` again with Debian's /usr/bin/python3 and the same
    arguments; when that has none either, exits with status 1 and says what to install."""
    try:
        import matplotlib
    except ImportError:
        here = os.path.realpath(sys.executable)
        if (here != os.path.realpath(DEBIAN_PYTHON) and os.access(DEBIAN_PYTHON, os.X_OK)
                and not os.environ.get("KDEM_PLOT_REEXEC")):
            env = dict(os.environ, KDEM_PLOT_REEXEC="1")
            os.execve(DEBIAN_PYTHON, [DEBIAN_PYTHON, os.path.abspath(script)] + sys.argv[1:], env)
        sys.exit(f"{os.path.basename(script)}: error: matplotlib is not installed for {sys.executable}; "
                 f"install python3-matplotlib (Debian; scripts/setup.sh does) and run "
                 f"{DEBIAN_PYTHON} {script}")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def read_thermo(path):
    """(header, {column: [float]}); a row cut short by a killed run is skipped, a value that is
    not a number is NaN."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise SystemExit(f"{path} is empty")
    header, data = rows[0], rows[1:]
    cols = {name: [] for name in header}
    for r in data:
        if len(r) != len(header):
            continue
        for name, v in zip(header, r):
            try:
                cols[name].append(float(v))
            except ValueError:
                cols[name].append(float("nan"))
    return header, cols


def read_phases(thermo_path):
    """[(name, start_step, end_step)] of the run's [[phase]]s, from the summary.json beside
    thermo.csv; [] when there is none or it has no phases."""
    path = os.path.join(os.path.dirname(thermo_path) or ".", "summary.json")
    try:
        with open(path) as f:
            s = json.load(f)
    except (OSError, ValueError):
        return []
    return [(p["name"], int(p["start_step"]), int(p["end_step"])) for p in s.get("phases", [])]


def wall_names(header):
    """The walls of a thermo header: the names W with both W_position and W_stress columns (a
    sample column such as mean_stress, which has no position, is not a wall)."""
    cols = set(header)
    return [h[: -len("_position")] for h in header
            if h.endswith("_position") and h[: -len("_position")] + "_stress" in cols]


def volumetric_strain(c):
    """volumetric_strain column, else 1 - V/V0 from sample_volume (the first V > 0 as V0);
    None when neither exists."""
    if "volumetric_strain" in c:
        return c["volumetric_strain"]
    if "sample_volume" in c:
        v = c["sample_volume"]
        v0 = next((x for x in v if x > 0 and not math.isnan(x)), None)
        if v0 is None:
            return None
        return [1.0 - x / v0 if x > 0 else float("nan") for x in v]
    return None


def segments(steps, phases, strain=None):
    """[(label, [row indices])]: the rows of each phase (a row at step s belongs to the phase
    with start < s <= end; the first phase also holds the rows up to its start), so that a
    quantity a phase resets (reset_strain) is never joined across phases. Without phases: one
    segment (label None), split where `strain` (if given) falls back towards zero (a reset seen
    in thermo.csv alone), labelled "part K"."""
    if phases:
        out = []
        for k, (name, start, end) in enumerate(phases):
            rows = [i for i, s in enumerate(steps) if (start < s <= end) or (k == 0 and s <= start)]
            if rows:
                out.append((name, rows))
        return out
    cuts = [0]
    if strain is not None:
        for i in range(1, len(strain)):
            a, b = strain[i - 1], strain[i]
            if a == a and b == b and a - b > max(1e-4, 0.5 * abs(a)):
                cuts.append(i)
    cuts.append(len(steps))
    if len(cuts) == 2:
        return [(None, list(range(len(steps))))]
    return [(f"part {k + 1}", list(range(cuts[k], cuts[k + 1]))) for k in range(len(cuts) - 1)]


def pick(values, rows):
    return [values[i] for i in rows]


def segment_lines(label, x, y, segs):
    """{label or "label: phase": [xs, ys]} for each segment."""
    return {(label if name is None else f"{label}: {name}"): [pick(x, rows), pick(y, rows)] for name, rows in segs}
