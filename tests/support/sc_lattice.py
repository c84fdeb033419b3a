"""The simple-cubic Hertz-Mindlin lattice of the wave closed forms (docs/waves.md "Simple-cubic
Hertzian lattice"), shared by tests/verification/test_sc_lattice_waves.py and
perf/wave_convergence.py: glass beads of radius R at isotropic stress p, NX x NX x nz grains in a
periodic box that fits the lattice exactly (spacing d = 2R - delta), so it starts in equilibrium
at p. Layer 0 is the driven source, layers NEAR and FAR the receivers."""
import csv
import math

# Glass beads, radius 1 mm, at p = 100 kPa.
R, rho_s, E, nu, p = 1.0e-3, 2500.0, 7.0e10, 0.25, 1.0e5
NX, NEAR, FAR = 3, 20, 70
PER_LAYER = NX * NX


def figures():
    """(d, delta, a, k_n, k_t, m): spacing, Hertz overlap at the contact force F = p d^2, contact
    radius a = sqrt(R* delta), k_n = 2 E* a, k_t = 8 G* a, grain mass (SI units)."""
    E_star = E / (2 * (1 - nu * nu))  # two equal grains: 1 / E* = 2 (1 - nu^2) / E
    G_star = E / (2 * (1 + nu)) / (2 * (2 - nu))  # 1 / G* = 2 (2 - nu) / G
    R_star = R / 2
    delta = 0.0
    for _ in range(50):  # F(delta) = (4/3) E* sqrt(R*) delta^1.5 = p d^2, d = 2R - delta
        delta = (p * (2 * R - delta) ** 2 / (4.0 / 3.0 * E_star * math.sqrt(R_star))) ** (2.0 / 3.0)
    a = math.sqrt(R_star * delta)
    return 2 * R - delta, delta, a, 2 * E_star * a, 8 * G_star * a, rho_s * 4.0 / 3.0 * math.pi * R ** 3


def layer(k):
    """The tags of layer k."""
    return list(range(k * PER_LAYER, (k + 1) * PER_LAYER))


def write_grains(path, d, nz):
    """The lattice's grains as a kdem grain CSV (tag, x, y, z, radius)."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["tag", "x", "y", "z", "radius"])
        for k in range(nz):
            for j in range(NX):
                for i in range(NX):
                    w.writerow([k * PER_LAYER + j * NX + i, repr((i + 0.5) * d), repr((j + 0.5) * d),
                                repr((k + 0.5) * d), repr(R)])


def scene_text(d, nz, dt, steps, A, T, drive, extra_groups="", extra_output=""):
    """The scene: the lattice (grains from lattice.csv beside the scene), hertz-mindlin, the
    source driven with `drive` (a TOML array of three components reading A and T), receivers
    source, near and far."""
    return f"""
[run]
dt = {dt!r}
steps = {steps}
thermo_every = {steps}
[variables]
A = {A!r}
T = {T!r}
[domain]
box = [[0.0, {NX * d!r}], [0.0, {NX * d!r}], [0.0, {nz * d!r}]]
periodic = true
gravity = [0.0, 0.0, 0.0]
[[material]]
name = "glass"
density = {rho_s!r}
youngs_modulus = {E!r}
poisson_ratio = {nu!r}
friction = 0.5
[contact]
law = "hertz-mindlin"
[grains]
material = "glass"
file = "lattice.csv"
[[group]]
name = "source"
ids = {layer(0)}
displacement = {drive}
[[group]]
name = "near"
ids = {layer(NEAR)}
[[group]]
name = "far"
ids = {layer(FAR)}
{extra_groups}
[output]
{extra_output}receivers = ["source", "near", "far"]
"""
