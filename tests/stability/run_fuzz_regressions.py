#!/usr/bin/env python3
"""Every input the fuzzer found (tests/stability/fuzz_regressions/, scripts/fuzz.sh) through the
kdem binary: `kdem check` must refuse it with exit 2 and one "kdem: error:" message, never crash,
abort or report a sanitizer finding. Scene inputs are checked as they are; grain CSV inputs as
the [grains] file of a valid scene (tests/stability/fuzz_regressions/csv_host.toml).

Usage: run_fuzz_regressions.py --kdem PATH
(The library-level replay, stability:fuzz_regressions:<target>, runs the same files through the
fuzz targets' entry points; this one checks the command-line contract: exit code and message.)
"""
import argparse, os, shutil, subprocess, sys, tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
REG = os.path.join(HERE, "fuzz_regressions")


def check(kdem, scene):
    p = subprocess.run([kdem, "check", scene], capture_output=True, text=True, errors="replace", timeout=120)
    bad = [w for w in ("Assertion", "Sanitizer", "runtime error", "terminate called") if w in p.stderr]
    ok = p.returncode == 2 and p.stderr.startswith("kdem: error:") and not bad
    return ok, p.returncode, p.stderr.strip().splitlines()[:3]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--kdem", required=True)
    a = ap.parse_args()
    kdem = os.path.abspath(a.kdem)
    failed = n = 0
    with tempfile.TemporaryDirectory() as tmp:
        for target in ("scene", "grain_csv"):
            d = os.path.join(REG, target)
            for name in sorted(os.listdir(d)) if os.path.isdir(d) else []:
                src = os.path.join(d, name)
                if name.startswith(".") or not os.path.isfile(src):
                    continue
                n += 1
                if target == "scene":
                    scene = os.path.join(tmp, "scene.toml")
                    shutil.copyfile(src, scene)
                else:
                    scene = os.path.join(tmp, "host.toml")
                    shutil.copyfile(os.path.join(REG, "csv_host.toml"), scene)
                    shutil.copyfile(src, os.path.join(tmp, "grains.csv"))
                ok, rc, msg = check(kdem, scene)
                print(("ok:  " if ok else "FAIL:"), f"{target}/{name}: exit {rc}: {' | '.join(msg)}")
                failed += 0 if ok else 1
    print(f"{n} inputs, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
