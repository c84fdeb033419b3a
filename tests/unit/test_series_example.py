#!/usr/bin/env python3
"""ctest: run kdem with an HDF5 time series, then run the h5py example of docs/output.md
verbatim (the ```python block after the "h5py-example" marker) in the run's directory.
usage: test_series_example.py KDEM_EXE OUTPUT_MD WORKDIR"""
import os
import re
import shutil
import subprocess
import sys

kdem, doc, work = sys.argv[1:4]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
scene = """
[run]
dt = 1.0e-6
steps = 40
thermo_every = 10
seed = 3
[domain]
box = [[0.0, 0.0065], [0.0, 0.0065], [0.0, 0.0065]]
periodic = [true, true, true]
gravity = [0.0, 0.0, 0.0]
[[material]]
name = "glass"
density = 2500.0
youngs_modulus = 6.3e10
poisson_ratio = 0.2
friction = 0.3
[contact]
law = "hooke"
kn = 2.0e4
kt = 5.714e3
gamma_n = 2.5e4
gamma_t = 0.0
[grains]
material = "glass"
[grains.generate]
count = 50
radius = { distribution = "uniform", min = 0.4e-3, max = 0.6e-3 }
region = "box"
method = "random-loose"
velocity_rms = 1.0
[output]
dir = "out"
series_every = 10
series_fields = ["tag", "position", "velocity", "radius", "force"]
"""
with open(os.path.join(work, "scene.toml"), "w") as f:
    f.write(scene)
r = subprocess.run([kdem, "run", "scene.toml", "-q"], cwd=work, capture_output=True, text=True)
assert r.returncode == 0, r.stderr
assert os.path.exists(os.path.join(work, "out", "series.h5"))
assert not os.path.exists(os.path.join(work, "out", "series.h5.tmp"))

text = open(doc).read()
m = re.search(r"<!-- h5py-example -->\s*```python\n(.*?)```", text, re.S)
assert m, "docs/output.md has no ```python block after <!-- h5py-example -->"
example = m.group(1)
assert len(example.strip().splitlines()) <= 14, "the example should stay about 10 lines"
r = subprocess.run([sys.executable, "-c", example], cwd=work, capture_output=True, text=True)
assert r.returncode == 0, r.stderr
lines = r.stdout.strip().splitlines()
print(r.stdout)
# The example prints the field list, then one line per frame: step, time, shape, mean speed.
assert "position" in lines[0], lines[0]
frames = lines[1:]
assert len(frames) == 5, frames                      # steps 0, 10, 20, 30, 40
assert frames[0].split()[0] == "0" and frames[-1].split()[0] == "40", frames
assert "(50, 3)" in frames[0], frames[0]
print("h5py example OK")
