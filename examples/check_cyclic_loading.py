#!/usr/bin/env python3
"""Checks the CSV of kdem_example_cyclic_loading: the measured axial strain follows the
prescribed sinusoid (largest difference < 1 % of the amplitude), and the deviator stress q
follows the loading (its range over the cycles is more than 5 % of the mean stress p)."""
import csv
import sys

rows = list(csv.DictReader(open(sys.argv[1])))
if len(rows) < 20:
    sys.exit(f"{sys.argv[1]}: {len(rows)} rows, expected at least 20")
amp = max(abs(float(r["prescribed_strain"])) for r in rows)
err = max(abs(float(r["axial_strain"]) - float(r["prescribed_strain"])) for r in rows)
q = [float(r["deviator_stress"]) for r in rows]
p = sum(float(r["mean_stress"]) for r in rows) / len(rows)
print(f"{len(rows)} rows: strain amplitude {amp:.4g}, largest strain error {err:.3g} "
      f"({err / amp:.2%}), q from {min(q):.4g} to {max(q):.4g} Pa, mean p {p:.4g} Pa")
if not (amp > 0 and err < 0.01 * amp):
    sys.exit("the measured axial strain does not follow the prescribed one")
if not (max(q) - min(q) > 0.05 * p):
    sys.exit("the deviator stress does not respond to the loading")
