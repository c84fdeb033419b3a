#!/usr/bin/env python3
"""Extreme cases run through the kdem binary (scenes/extreme/ and scenes/examples/).

Usage: run_extreme.py --kdem PATH CASE   (CASE: see CASES below; ctest runs each one)
Each case states its expectation: exit 0 with finite thermo rows and a physical check, or a
refusal (exit 2) / a stop (exit 3) with a message naming the cause.
"""
import argparse, csv, math, os, re, subprocess, sys, tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
EXTREME = os.path.join(ROOT, "scenes", "extreme")
TWO = os.path.join(ROOT, "scenes", "examples", "two_grain_collision.toml")
KDEM = None


def kdem(*args, out=None):
    argv = [KDEM] + list(args)
    if args[0] == "run":
        argv += ["--out", out, "--quiet"]
    p = subprocess.run(argv, capture_output=True, text=True, timeout=600)
    return p.returncode, p.stdout, p.stderr


def critical(scene):
    rc, out, err = kdem("check", scene)
    assert rc == 0, err
    return float(re.search(r"critical time step:\s+(\S+) s", out).group(1))


def rows(out):
    with open(os.path.join(out, "thermo.csv")) as f:
        r = list(csv.DictReader(f))
    for x in r:
        for k, v in x.items():
            assert math.isfinite(float(v)), f"non-finite {k} = {v} at step {x['step']}"
    return r


def ke(r):
    return [float(x["kinetic_energy"]) for x in r]


def expect(cond, what):
    if not cond:
        raise AssertionError(what)
    print("ok:", what)


def run_ok(tmp, scene, *sets):
    args = ["run", scene]
    for s in sets:
        args += ["--set", s]
    rc, out, err = kdem(*args, out=tmp)
    expect(rc == 0, f"{os.path.basename(scene)} {' '.join(sets)} exits 0 (got {rc}: {err.strip()[-300:]})")
    return rows(tmp)


def dt_fractions(tmp, name):
    scene = os.path.join(EXTREME, name + ".toml")
    crit = critical(scene)
    for f in (0.5, 0.9, 1.0):
        r = run_ok(tmp, scene, f"run.dt={crit * f!r}", "run.steps=" + str(int(400 * 0.2 / f)))
        k = ke(r)
        expect(abs(k[-1] - k[0]) <= 0.05 * k[0], f"{name} at {f} x critical: KE after/before = {k[-1] / k[0]:.6f} (undamped; within 5 %: the Rayleigh step resolves a slow soft contact in a few steps)")
    rc, _, err = kdem("run", scene, "--set", f"run.dt={crit * 1.5!r}", out=tmp)
    expect(rc == 3 and "is above the critical time step" in err, f"{name} at 1.5 x critical refused with exit 3 ({err.strip()[:120]}...)")
    rc, _, err = kdem("run", scene, "--set", f"run.dt={crit * 1.5!r}", "--set", "run.force_dt=true", "--set", "run.steps=60", out=tmp)
    if rc == 0:
        rows(tmp)
        print(f"ok: {name} at 1.5 x critical with force_dt survives (finite thermo rows)")
    else:
        expect(rc == 3 and "step" in err and "tag" in err, f"{name} at 1.5 x critical with force_dt stopped by the guard with exit 3 ({err.strip()})")


def case_stiff(tmp):
    dt_fractions(tmp, "hertz_stiff")


def case_soft(tmp):
    dt_fractions(tmp, "hertz_soft")


def case_hooke_dt_one(tmp):
    # Hooke at 1.0 x its critical step (2 sqrt(m_min / k_n)): a contact of two equal grains lasts
    # pi sqrt(m*/k) ~ 1.1 steps. Either it runs (finite) or a guard stops it with exit 3.
    rc, _, err = kdem("run", TWO, "--set", "run.dt_safety=1.0", out=tmp)
    if rc == 0:
        rows(tmp)
        print("ok: hooke at 1.0 x critical runs (finite rows)")
    else:
        expect(rc == 3 and "step" in err, f"hooke at 1.0 x critical stopped with exit 3: {err.strip()}")


def case_impact_100(tmp):
    scene = os.path.join(EXTREME, "impact_100ms.toml")
    rc, _, err = kdem("run", scene, out=tmp)
    expect(rc == 3, f"100 m/s impact stops with exit 3 (got {rc}: {err.strip()})")
    expect(re.search(r"step \d+: grains tag 0 and tag 1 overlap by \S+ x the smaller radius, above the overlap limit 0.5", err),
           f"message names step, tags, ratio and limit: {err.strip()}")
    # Without the limit, the grains pass through each other and one leaves the box: still exit 3.
    rc, _, err = kdem("run", scene, "--set", "run.overlap_limit=0", out=tmp)
    expect(rc == 3 and "left the domain" in err, f"overlap_limit = 0: the run is stopped later by the domain check ({err.strip()})")


def case_impact_speeds(tmp):
    # Undamped Hooke: max overlap = v_rel sqrt(m*/k) = 2 v x 7.24e-5 s -> ratio 0.01448 v (R = 0.01).
    for v in (1.0, 10.0, 40.0):
        vel = f"grains.velocities=[[{v}, 0.0, 0.0], [{-v}, 0.0, 0.0]]"
        rc, _, err = kdem("run", TWO, "--set", vel, out=tmp)
        expected = 2 * v * math.sqrt(0.5 * 2500.0 * 4.0 / 3.0 * math.pi * 0.01 ** 3 / 1.0e6) / 0.01
        if expected > 0.5:
            expect(rc == 3 and "overlap limit 0.5" in err, f"{v} m/s: closed-form ratio {expected:.3f} > 0.5: exit 3 ({err.strip()})")
        else:
            expect(rc == 0, f"{v} m/s: exit 0 ({err.strip()})")
            mx = max(float(x["max_overlap_ratio"]) for x in rows(tmp))
            expect(abs(mx / expected - 1) < 0.03, f"{v} m/s: max_overlap_ratio {mx:.5f} vs closed form {expected:.5f}")


def case_friction(tmp):
    vel = "grains.velocities=[[0.5, 0.2, 0.0], [-0.5, -0.2, 0.0]]"  # oblique: tangential sliding
    pos = "grains.positions=[[-0.0105, -0.005, 0.0], [0.0105, 0.005, 0.0]]"
    for mu in (0.0, 10.0):
        r = run_ok(tmp, TWO, vel, pos, f"material[0].friction={mu}")
        k = ke(r)
        expect(k[-1] <= k[0] * (1 + 1e-3), f"friction {mu}: no energy created (KE after/before {k[-1] / k[0]:.6f})")


def case_restitution(tmp):
    r = run_ok(tmp, TWO)
    k = ke(r)
    expect(abs(k[-1] / k[0] - 1) < 1e-3, f"restitution 1 (undamped): KE after/before = {k[-1] / k[0]:.6f}")
    r = run_ok(tmp, TWO, "contact.gamma_n=27000.0")  # ~ critical damping 2 sqrt(k/m*) = 2.76e4 1/s
    k = ke(r)
    expect(k[-1] / k[0] < 0.01, f"restitution near 0 (gamma_n ~ critical): KE after/before = {k[-1] / k[0]:.2e}")


def energy_drift(tmp, steps, bound):
    scene = os.path.join(EXTREME, "periodic_bounce.toml")
    # A row every 100 steps (contacts last ~55): a sparser sampling misses most collisions.
    r = run_ok(tmp, scene, f"run.steps={steps}", "run.thermo_every=100")
    k0 = float(r[0]["kinetic_energy"])
    free = [float(x["kinetic_energy"]) for x in r if float(x["contacts"]) == 0]
    n_coll = sum(1 for a, b in zip(r, r[1:]) if float(a["contacts"]) == 0 and float(b["contacts"]) > 0)
    drift = max(abs(k - k0) / k0 for k in free)
    expect(n_coll >= steps // 2000, f"{n_coll} collisions in {steps} steps")
    expect(drift < bound, f"{steps} steps: max |KE - KE0| / KE0 between collisions = {drift:.3e} < {bound}")


def case_energy_short(tmp):
    energy_drift(tmp, 20000, 2e-3)


def case_energy_long(tmp):
    # Measured: 634 collisions, 4.6e-3 (20k steps: 8.6e-4): each collision's O(dt^2) error has
    # its own phase, so they add up like a random walk (~ sqrt(collisions)), not linearly.
    energy_drift(tmp, 1000000, 1e-2)


def gas_energy(tmp, steps, bound):
    # 27 grains, many contacts (scenes/extreme/periodic_gas.toml): conservative (friction 0, no
    # dashpot), so E_kin + E_elastic (energy_balance with the audit on) must stay at its start
    # value and nothing may be reported dissipated.
    scene = os.path.join(EXTREME, "periodic_gas.toml")
    every = max(100, steps // 2000)
    r = run_ok(tmp, scene, f"run.steps={steps}", f"run.thermo_every={every}")
    e = [float(x["energy_balance"]) for x in r]
    e0 = e[0]
    dev = max(abs(x - e0) / e0 for x in e)
    tenth = max(1, len(e) // 10)
    drift = (sum(e[-tenth:]) / tenth - sum(e[:tenth]) / tenth) / e0
    n_contacts = sum(1 for x in r if float(x["contacts"]) > 0)
    diss = max(abs(float(x["energy_dissipated"])) for x in r)
    print(f"{steps} steps: max |E - E0| / E0 = {dev:.3e}, drift (mean of the last tenth - first tenth) / E0 = "
          f"{drift:.3e}, rows with contacts {n_contacts} of {len(r)}")
    expect(n_contacts > len(r) // 10, f"contacts in {n_contacts} of {len(r)} thermo rows")
    expect(diss <= 1e-12 * e0, f"no dissipation reported (max |energy_dissipated| {diss:.3e} J)")
    expect(dev < bound, f"{steps} steps: max |E_kin + E_elastic - E0| / E0 = {dev:.3e} < {bound}")


def case_gas_short(tmp):
    gas_energy(tmp, 20000, 1e-3)


def case_gas_long(tmp):
    # The error of each contact's onset and end (O(dt^2), random sign) adds up like a random
    # walk, ~ sqrt(steps): 5.6e-4 after 2e4 steps, 5.6e-3 after 1e6 (measured), no secular drift.
    gas_energy(tmp, 1000000, 1e-2)


CASES = {k[5:]: v for k, v in globals().items() if k.startswith("case_")}

if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--kdem", required=True)
    ap.add_argument("case", choices=sorted(CASES))
    a = ap.parse_args()
    KDEM = os.path.abspath(a.kdem)
    with tempfile.TemporaryDirectory() as tmp:
        try:
            CASES[a.case](tmp)
        except AssertionError as e:
            print("FAIL:", e)
            sys.exit(1)
