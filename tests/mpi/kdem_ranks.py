#!/usr/bin/env python3
"""The kdem executable on 1, 2 and 4 MPI ranks (tests/mpi, ctest label "mpi").

  kdem_ranks.py --kdem KDEM --mpiexec MPIEXEC --work DIR CASE

CASE:
  dense | walls | bonded | grow   run tests/mpi/scenes/CASE.toml for 200 steps on 1, 2 and 4 ranks
      (mpiexec -n N kdem run ...): every thermo.csv column agrees with the 1-rank run to 1e-10
      relative at every row (thermo every 10 steps); the integral columns (contacts, bond counts,
      wall contacts) are identical; summary.json says N ranks and the same grains, rebuilds and
      final row; only rank 0 wrote files (the same file set on every rank count). walls (np4 with
      [domain] grid = [2, 2, 1], x and y cut): the
      servo walls moved and their forces are those of all ranks' grains (a wall force not
      reduced over ranks moves the servo differently on 2 and 4 ranks); its servo targets read
      [variables] and its thermo.csv ends with user columns ([[output.column]]), compared as
      every column. bonded: bonds broke. grow: a [[phase]] grow expanded the radii (grain volume
      x 1.4 or more) until the grains press on each other (contacts, mean stress > 0).
  restart  dense scene on 2 ranks with a checkpoint at step 100 and 200 steps; restarted
      through `kdem run --restart` on 1 and 4 ranks: rows 100..200 agree with the 2-rank run
      to 1e-10.
  signals  tests/mpi/scenes/signals.toml (a chain driven by a [[phase.group]], receivers, one of
      them a block of 100 grains cut by the sub-domain faces) on 1, 2 and 4 ranks: every column
      of signals.csv agrees with the 1-rank run to 1e-10 of that column's largest magnitude at
      every row; written on 2 ranks with a checkpoint at step 400 and restarted from it on 1 and
      4 ranks into the same folder: the same file.
  errors   exit status and messages under 2 ranks: a scene error (exit 2, printed once), an
      output directory rank 0 cannot create (exit 2, no hang), a grain leaving the box
      (exit 3 on every rank, summary.json "numerical_error" written by rank 0), an error of rank 0
      alone mid-run (the job is aborted after the grace period with exit 2), a deforming
      periodic cell (refused on more than one rank, exit 2).
"""
import argparse
import csv
import json
import math
import os
import shutil
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
REL = 1e-10
INTEGRAL = ("contacts", "bonds_intact", "bonds_broken", "bonds_broken_tension", "bonds_broken_compression",
            "bonds_broken_shear", "bonds_broken_torsion", "step", "rattlers", "phase")


TENSOR = ("stress_xx", "stress_yy", "stress_zz", "stress_xy", "stress_xz", "stress_yz")
PRINCIPAL = ("principal_stress_1", "principal_stress_2", "principal_stress_3")
FABRIC = ("fabric_xx", "fabric_yy", "fabric_zz", "fabric_xy", "fabric_xz", "fabric_yz")


def scale_group(name, names):
    """The columns whose size sets the round-off scale of column `name`: a vector's components
    (NAME_x/_y/_z) are compared relative to the vector's size (a tangential component far below
    the normal one carries the normal one's round-off), the stress tensor's components and principal values and the fabric
    tensor's components relative to the tensor's (a shear component or principal value near zero
    carries the largest one's), anything else to itself."""
    for tensor in (TENSOR + PRINCIPAL, FABRIC):
        if name in tensor:
            return [q for q in tensor if q in names]
    xyz = [name[:-2] + s for s in ("_x", "_y", "_z")]
    if name[-2:] in ("_x", "_y", "_z") and all(q in names for q in xyz):
        return xyz
    return [name]


def fail(msg):
    print("FAIL: " + msg, flush=True)
    sys.exit(1)


def mpirun(args, np, cmd, timeout=240, check=True):
    env = dict(os.environ)
    env.update({"OMP_NUM_THREADS": "1", "OMP_PROC_BIND": "false", "OMPI_ALLOW_RUN_AS_ROOT": "1",
                "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1", "OMPI_MCA_rmaps_base_oversubscribe": "1"})
    full = [args.mpiexec, "-n", str(np)] + [args.kdem] + cmd
    print("$ " + " ".join(full), flush=True)
    p = subprocess.run(full, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=timeout)
    if check and p.returncode != 0:
        fail("exit %d\nstdout:\n%s\nstderr:\n%s" % (p.returncode, p.stdout, p.stderr))
    return p


def read_thermo(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    return rows[0], [[float(v) for v in r] for r in rows[1:]]


def compare_thermo(ref_path, path, label, first_step=None):
    h0, r0 = read_thermo(ref_path)
    h1, r1 = read_thermo(path)
    if h0 != h1:
        fail("%s: columns differ:\n%s\n%s" % (label, h0, h1))
    if first_step is not None:
        r0 = [r for r in r0 if r[0] >= first_step]
    if [r[0] for r in r0] != [r[0] for r in r1]:
        fail("%s: thermo steps differ: %s vs %s" % (label, [r[0] for r in r0], [r[0] for r in r1]))
    group = {k: [h0.index(q) for q in scale_group(name, h0)] for k, name in enumerate(h0)}
    worst = 0.0
    for a, b in zip(r0, r1):
        for k, (name, x, y) in enumerate(zip(h0, a, b)):
            integral = name in INTEGRAL or name.endswith("_contacts")
            if integral and x != y:
                fail("%s: %s differs at step %d: %r vs %r (must be identical)" % (label, name, a[0], x, y))
            scale = max(abs(x), abs(y))
            scale = max([scale] + [abs(a[j]) for j in group[k]] + [abs(b[j]) for j in group[k]])
            if math.isnan(x) or math.isnan(y) or abs(x - y) > REL * scale:
                fail("%s: %s differs at step %d: %r vs %r (relative %.3g > %g)"
                     % (label, name, a[0], x, y, abs(x - y) / scale, REL))
            if x != y:
                worst = max(worst, abs(x - y) / scale)
    print("%s: %d rows x %d columns agree (largest relative difference %.3g)" % (label, len(r0), len(h0), worst))
    return h0, r0


def check_console(p, np):
    """Rank 0 alone prints, in whole lines: one final summary on stdout (its "kdem: ended: ..."
    line, two more "kdem: " lines and the files, indented), one start-up line and,
    on several ranks, one thread-choice line on stderr; no Kokkos oversubscription warning
    (kdem's thread line replaces it, also where 4 ranks share 2 cores)."""
    out_lines = [l for l in p.stdout.splitlines() if l.strip()]
    err_lines = p.stderr.splitlines()
    if (sum(l.startswith("kdem: ended: ") for l in out_lines) != 1 or sum(l.startswith("kdem: ") for l in out_lines) != 3
            or not all(l.startswith("kdem: ") or l.startswith("  ") for l in out_lines)):
        fail("np%d: expected one whole final summary from rank 0 on stdout, got:\n%s" % (np, p.stdout))
    starts = [l for l in err_lines if "grains, 200 steps" in l]
    if len(starts) != 1 or not starts[0].startswith("kdem: "):
        fail("np%d: expected one whole start-up line (rank 0), got:\n%s" % (np, p.stderr))
    threads = [l for l in err_lines if " per rank" in l]
    if len(threads) != (1 if np > 1 else 0) or (threads and not threads[0].startswith("kdem: ")):
        fail("np%d: expected %d whole thread-choice line(s), got:\n%s" % (np, 1 if np > 1 else 0, p.stderr))
    if "oversubscribing" in p.stdout + p.stderr:
        fail("np%d: Kokkos' oversubscription warning was printed:\n%s%s" % (np, p.stdout, p.stderr))


def run_case(args, case):
    scene = os.path.join(HERE, "scenes", case + ".toml")
    outs = {}
    for np in (1, 2, 4):
        out = os.path.join(args.work, "%s_np%d" % (case, np))
        shutil.rmtree(out, ignore_errors=True)
        extra = []
        if case == "walls" and np == 4:
            # [domain] grid: x and y cut (the automatic grid would be 1 x 2 x 2), so the zhi
            # servo's contacts are spread over all four ranks.
            extra = ["--set", "domain.grid=[2, 2, 1]"]
        p = mpirun(args, np, ["run", scene, "--out", out] + extra)
        check_console(p, np)
        if extra:
            grid = json.load(open(os.path.join(out, "summary.json"))).get("grid")
            if grid != [2, 2, 1]:
                fail("np4: [domain] grid not used: summary.json grid = %r" % grid)
        outs[np] = out
    files = {np: sorted(os.listdir(outs[np])) for np in outs}
    for np in (2, 4):
        if files[np] != files[1]:
            fail("np%d wrote %s, np1 %s (only rank 0 writes)" % (np, files[np], files[1]))
    sums = {np: json.load(open(os.path.join(outs[np], "summary.json"))) for np in outs}
    for np in (2, 4):
        if sums[np]["ranks"] != np:
            fail("np%d: summary.json ranks = %r" % (np, sums[np]["ranks"]))
        for key in ("grains", "steps", "rebuilds", "status"):
            if sums[np][key] != sums[1][key]:
                fail("np%d: summary.json %s = %r, np1 %r" % (np, key, sums[np][key], sums[1][key]))
        # The final row is the last thermo row: compared as there, with scale_group (walls np2
        # ylo_force_x differs by 4e-10 of itself at step 170).
        f1, fn = sums[1]["final"], sums[np]["final"]
        if sorted(f1) != sorted(fn):
            fail("np%d: summary.json final keys differ: %s vs %s" % (np, sorted(fn), sorted(f1)))
        for k, v in f1.items():
            parts = scale_group(k, f1)
            scale = max([abs(f1[q]) for q in parts] + [abs(fn[q]) for q in parts])
            if v is None or fn[k] is None or abs(v - fn[k]) > REL * scale:
                fail("np%d: summary.json final %s = %r, np1 %r" % (np, k, fn[k], v))
        compare_thermo(os.path.join(outs[1], "thermo.csv"), os.path.join(outs[np], "thermo.csv"),
                       "%s np%d vs np1" % (case, np))
    head, rows = read_thermo(os.path.join(outs[1], "thermo.csv"))
    col = {n: i for i, n in enumerate(head)}
    if rows[-1][col["step"]] != 200:
        fail("the run did not reach step 200")
    if sums[1]["rebuilds"] < 3:
        fail("only %d rebuilds: grains barely moved" % sums[1]["rebuilds"])
    if case == "dense":
        if min(r[col["contacts"]] for r in rows[4:]) < 100:
            fail("dense: too few contacts")
    if case == "walls":
        for w in ("xhi", "zhi"):
            moved = abs(rows[-1][col[w + "_position"]] - rows[0][col[w + "_position"]])
            if not moved > 1e-7:
                fail("walls: servo wall %s did not move (%g m)" % (w, moved))
            if max(r[col[w + "_contacts"]] for r in rows) < 5:
                fail("walls: %s touches too few grains" % w)
            if not max(r[col[w + "_force"]] for r in rows) > 0:
                fail("walls: %s pushes no grain" % w)
        if head[-3:] != ["p_kpa", "q_kpa", "lid_over_side"]:
            fail("walls: the user columns are not the last thermo columns: %s" % head[-4:])
        print("walls: xhi moved %.3g m, zhi %.3g m" % (
            rows[-1][col["xhi_position"]] - rows[0][col["xhi_position"]],
            rows[-1][col["zhi_position"]] - rows[0][col["zhi_position"]]))
    if case == "grow":
        v0, v1 = rows[0][col["grain_volume"]], rows[-1][col["grain_volume"]]
        if not v1 > 1.4 * v0:
            fail("grow: the grain volume grew by %.4g only" % (v1 / v0))
        if rows[-1][col["contacts"]] < 500 or not rows[-1][col["mean_stress"]] > 0:
            fail("grow: the grown grains do not press on each other (%d contacts)" % rows[-1][col["contacts"]])
        print("grow: grain volume x %.4g, %d contacts, mean stress %.4g Pa after 200 steps" % (
            v1 / v0, rows[-1][col["contacts"]], rows[-1][col["mean_stress"]]))
    if case == "bonded":
        broken = rows[-1][col["bonds_broken"]]
        intact = rows[-1][col["bonds_intact"]]
        if not (broken >= 10 and intact > 0):
            fail("bonded: %d bonds broken, %d intact (expected some of each)" % (broken, intact))
        print("bonded: %d bonds broken, %d intact after 200 steps" % (broken, intact))


def run_restart(args):
    scene = os.path.join(HERE, "scenes", "dense.toml")
    out2 = os.path.join(args.work, "restart_np2")
    shutil.rmtree(out2, ignore_errors=True)
    mpirun(args, 2, ["run", scene, "--out", out2, "--quiet", "--set", "output.checkpoint_every=100",
                     "--set", "output.checkpoint_keep=5"])
    ckpt = os.path.join(out2, "checkpoint-100.h5")
    if not os.path.exists(ckpt):
        fail("no %s (files: %s)" % (ckpt, os.listdir(out2)))
    for np in (1, 4):
        out = os.path.join(args.work, "restart_np2_to_np%d" % np)
        shutil.rmtree(out, ignore_errors=True)
        p = mpirun(args, np, ["run", scene, "--out", out, "--restart", ckpt])
        if "at step 100 (written on 2 ranks)" not in p.stderr:
            fail("np%d: restart line missing:\n%s" % (np, p.stderr))
        compare_thermo(os.path.join(out2, "thermo.csv"), os.path.join(out, "thermo.csv"),
                       "restart written on 2 ranks, read on %d" % np, first_step=100)


def compare_signals(ref_path, path, label):
    h0, r0 = read_thermo(ref_path)
    h1, r1 = read_thermo(path)
    if h0 != h1 or [r[0] for r in r0] != [r[0] for r in r1]:
        fail("%s: columns or steps differ:\n%s\n%s" % (label, h0, h1))
    worst = 0.0
    for k, name in enumerate(h0):
        scale = max(abs(r[k]) for r in r0 + r1)
        for a, b in zip(r0, r1):
            if math.isnan(a[k]) or math.isnan(b[k]) or abs(a[k] - b[k]) > REL * scale:
                fail("%s: %s differs at step %d: %r vs %r (column scale %g)" % (label, name, a[0], a[k], b[k], scale))
            if a[k] != b[k]:
                worst = max(worst, abs(a[k] - b[k]) / scale)
    print("%s: %d rows x %d columns agree (largest difference / column scale %.3g)" % (label, len(r0), len(h0), worst))


def run_signals(args):
    scene = os.path.join(HERE, "scenes", "signals.toml")
    outs = {}
    for np in (1, 2, 4):
        out = os.path.join(args.work, "signals_np%d" % np)
        shutil.rmtree(out, ignore_errors=True)
        extra = ["--set", "output.checkpoint_every=400"] if np == 2 else []
        mpirun(args, np, ["run", scene, "--out", out, "--quiet"] + extra)
        outs[np] = out
    ref = os.path.join(outs[1], "signals.csv")
    for np in (2, 4):
        compare_signals(ref, os.path.join(outs[np], "signals.csv"), "signals.csv np%d vs np1" % np)
    ckpt = os.path.join(outs[2], "checkpoint-400.h5")
    with open(os.path.join(outs[2], "signals.csv")) as f:
        written = f.read()
    for np in (1, 4):
        out = os.path.join(args.work, "signals_restart_np%d" % np)
        shutil.rmtree(out, ignore_errors=True)
        shutil.copytree(outs[2], out)
        mpirun(args, np, ["run", scene, "--out", out, "--quiet", "--restart", os.path.join(out, "checkpoint-400.h5")])
        with open(os.path.join(out, "signals.csv")) as f:
            again = f.read()
        if again.splitlines()[:82] != written.splitlines()[:82]:
            fail("restart on %d ranks: signals.csv rows before the checkpoint changed" % np)
        compare_signals(os.path.join(outs[2], "signals.csv"), os.path.join(out, "signals.csv"),
                        "signals.csv restarted from %s on %d ranks" % (os.path.basename(ckpt), np))


def run_errors(args):
    scene = os.path.join(HERE, "scenes", "dense.toml")
    # 1. An input error every rank finds: exit 2, one message (rank 0's).
    p = mpirun(args, 2, ["run", scene, "--set", "run.steps=-1"], check=False)
    if p.returncode != 2 or p.stderr.count("kdem: error:") != 1:
        fail("bad scene: exit %d, stderr:\n%s" % (p.returncode, p.stderr))
    print("scene error on 2 ranks: exit 2, one message")
    p = mpirun(args, 2, ["run", scene, "--set", "domain.grid=[3, 0, 0]"], check=False)
    if p.returncode != 2 or p.stderr.count("kdem: error:") != 1 or "cannot be made from 2 ranks" not in p.stderr:
        fail("impossible [domain] grid: exit %d, stderr:\n%s" % (p.returncode, p.stderr))
    print("[domain] grid = [3, 0, 0] on 2 ranks: exit 2, one message")
    # A deforming periodic cell is refused on more than one rank (the decomposition does not
    # follow the box): exit 2, one message naming the section.
    cell = os.path.join(args.work, "dense_cell.toml")
    with open(scene) as f:
        text = f.read()
    with open(cell, "w") as f:
        f.write(text + "\n[periodic_cell]\nz = { strain_rate = -0.1 }\n")
    p = mpirun(args, 2, ["check", cell], check=False)
    if (p.returncode != 2 or p.stderr.count("kdem: error:") != 1
            or "periodic_cell: a deforming periodic cell runs on one rank only" not in p.stderr):
        fail("[periodic_cell] on 2 ranks: exit %d, stderr:\n%s" % (p.returncode, p.stderr))
    print("[periodic_cell] on 2 ranks: exit 2, one message")
    # 2. Rank 0 cannot create the output directory: every rank stops (exit 2, no hang).
    blocker = os.path.join(args.work, "not_a_dir")
    with open(blocker, "w") as f:
        f.write("x")
    p = mpirun(args, 2, ["run", scene, "--out", os.path.join(blocker, "out")], check=False, timeout=60)
    if p.returncode != 2 or "cannot create output directory" not in p.stderr or "aborting" in p.stderr:
        fail("unwritable output: exit %d, stderr:\n%s" % (p.returncode, p.stderr))
    print("unwritable output directory on 2 ranks: exit 2, no abort")
    # 3. A numerical failure (a grain leaves the closed box) on every rank: exit 3, summary.json.
    out = os.path.join(args.work, "errors_numerical")
    shutil.rmtree(out, ignore_errors=True)
    walls = os.path.join(HERE, "scenes", "walls.toml")
    p = mpirun(args, 2, ["run", walls, "--out", out, "--quiet", "--set", "domain.gravity=[0.0, 0.0, -1.0e7]",
                         "--set", "run.steps=400"], check=False, timeout=120)
    if p.returncode != 3 or p.stderr.count("kdem: error:") != 1 or "aborting" in p.stderr:
        fail("numerical error: exit %d, stderr:\n%s" % (p.returncode, p.stderr))
    s = json.load(open(os.path.join(out, "summary.json")))
    if s["status"] != "numerical_error" or s["ranks"] != 2:
        fail("numerical error: summary.json %s" % s)
    print("numerical error on 2 ranks: exit 3, one message, summary.json status numerical_error")
    # 4. An error of rank 0 alone in the middle of the run (it cannot create bond_events.csv.tmp,
    #    a directory of that name is in the way) while rank 1 goes on into the next collective:
    #    after the grace period rank 0 aborts the job with its exit status (2), no hang.
    out = os.path.join(args.work, "errors_rank0_alone")
    shutil.rmtree(out, ignore_errors=True)
    os.makedirs(os.path.join(out, "bond_events.csv.tmp"))
    bonded = os.path.join(HERE, "scenes", "bonded.toml")
    os.environ["KDEM_MPI_ERROR_GRACE"] = "2"
    p = mpirun(args, 2, ["run", bonded, "--out", out, "--quiet"], check=False, timeout=120)
    del os.environ["KDEM_MPI_ERROR_GRACE"]
    if p.returncode != 2 or "bond events file" not in p.stderr or "aborting the job" not in p.stderr:
        fail("error of rank 0 alone: exit %d, stderr:\n%s" % (p.returncode, p.stderr))
    print("error of rank 0 alone on 2 ranks: aborted after the grace period, exit 2")
    # 5. A full disk (a 1 MiB tmpfs as the output folder; root only) under a collective HDF5
    #    write: the rank whose write fails leaves its HDF5 files unclosed (a close is collective
    #    and would wait for ever for the other rank, still inside the write) and reaches the exit
    #    agreement: exit 2 within the grace period naming the file, no hang; summary.json is
    #    absent or whole.
    out = os.path.join(args.work, "errors_disk_full")
    if os.path.ismount(out):
        subprocess.run(["umount", out])
    shutil.rmtree(out, ignore_errors=True)
    os.makedirs(out)
    if os.geteuid() != 0 or subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", out]).returncode != 0:
        print("full disk on 2 ranks: skipped (mounting a tmpfs needs root)")
        return
    try:
        os.environ["KDEM_MPI_ERROR_GRACE"] = "2"
        p = mpirun(args, 2, ["run", scene, "--out", out, "--quiet", "--set", "output.series_every=5", "--set",
                             "output.checkpoint_every=50", "--set", "run.steps=400"], check=False, timeout=60)
        del os.environ["KDEM_MPI_ERROR_GRACE"]
        if p.returncode != 2 or out + "/" not in p.stderr:
            fail("full disk: exit %d, stderr:\n%s" % (p.returncode, p.stderr))
        if os.path.exists(os.path.join(out, "summary.json.tmp")):
            fail("full disk: a partial summary.json.tmp is left")
        if os.path.exists(os.path.join(out, "summary.json")):
            s = json.load(open(os.path.join(out, "summary.json")))
            if s["status"] != "output_error":
                fail("full disk: summary.json %s" % s)
    finally:
        subprocess.run(["umount", out])
    print("full disk on 2 ranks: exit 2, no hang, no partial summary")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--kdem", required=True)
    ap.add_argument("--mpiexec", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("case", choices=["dense", "walls", "bonded", "grow", "restart", "errors", "signals"])
    args = ap.parse_args()
    os.makedirs(args.work, exist_ok=True)
    if args.case == "restart":
        run_restart(args)
    elif args.case == "errors":
        run_errors(args)
    elif args.case == "signals":
        run_signals(args)
    else:
        run_case(args, args.case)
    print("PASS")


if __name__ == "__main__":
    main()
