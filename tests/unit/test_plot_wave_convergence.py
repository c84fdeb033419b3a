#!/usr/bin/python3
"""perf/plot_wave_convergence.py on docs/perf/wave_convergence_sc_lattice.json: a PNG is written;
a file that is not a sweep result exits non-zero naming it. Prints PASS on success.

    test_plot_wave_convergence.py SCRIPT SWEEP_JSON WORKDIR
"""
import json
import os
import subprocess
import sys


def main():
    script, sweep, work = sys.argv[1:4]
    os.makedirs(work, exist_ok=True)
    png = os.path.join(work, "waves_convergence.png")
    if os.path.exists(png):
        os.remove(png)
    r = subprocess.run([sys.executable, script, sweep, "-o", png], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    with open(png, "rb") as f:
        head = f.read(8)
    assert head == b"\x89PNG\r\n\x1a\n", "not a PNG"
    assert os.path.getsize(png) > 10000, "PNG too small to hold two panels"
    # Both sweeps are found: the time-step sweep shares the pulse length, the other the dt.
    rows = json.load(open(sweep))["rows"]
    assert len({r["dt_factor"] for r in rows}) > 2 and len({r["pulse_layers"] for r in rows}) > 2
    bad = os.path.join(work, "bad.json")
    with open(bad, "w") as f:
        json.dump({"rows": [{"dt_factor": 0.1}]}, f)
    r = subprocess.run([sys.executable, script, bad, "-o", os.path.join(work, "bad.png")],
                       capture_output=True, text=True)
    assert r.returncode != 0 and "bad.json" in r.stderr and "not a wave_convergence.py result" in r.stderr, r.stderr
    print("PASS")


if __name__ == "__main__":
    main()
