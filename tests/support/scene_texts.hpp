#pragma once
// Scene texts (TOML) shared by the I/O tests: pieces (material, contact law, bond) and the
// scenes several tests use with small variations. Numbers are passed as the literals the scene
// holds. No dependency beyond the standard library.
#include <string>

namespace kdem::test {

// ---- Scene texts -----------------------------------------------------------------------------
// Pieces of TOML; numbers are given as the literals the scene holds.

inline std::string glass_material(const std::string& youngs = "7.0e10", const std::string& poisson = "0.25") {
  return "\n[[material]]\nname = \"glass\"\ndensity = 2500.0\nyoungs_modulus = " + youngs +
         "\npoisson_ratio = " + poisson + "\nfriction = 0.3\n";
}

inline std::string hooke_contact(const std::string& kn, const std::string& kt, const std::string& gamma_n,
                                 const std::string& gamma_t) {
  return "\n[contact]\nlaw = \"hooke\"\nkn = " + kn + "\nkt = " + kt + "\ngamma_n = " + gamma_n +
         "\ngamma_t = " + gamma_t + "\n";
}

inline std::string parallel_bond(const std::string& strength, const std::string& install_gap) {
  return "\n[bond]\nlaw = \"parallel\"\nnormal_stiffness = 1.0e10\nshear_stiffness = 1.0e10\ntensile_strength = " +
         strength + "\nshear_strength = " + strength + "\ninstall_gap = " + install_gap + "\ninstall = \"start\"\n";
}

// A dense, agitated, fully periodic gas of polydisperse grains (0.4..0.6 mm, random-loose,
// velocity_rms 3 m/s) in a cube of side `side`: many collisions, grains wrap across every face,
// and the Hooke law keeps tangential history.
struct GasScene {
  long steps = 200;
  int seed = 11;
  std::string side = "0.0065";
  std::string gravity_z = "-9.81";
  int count = 120;
};
inline std::string periodic_gas(const GasScene& g) {
  return "\n[run]\ndt = \"auto\"\ndt_safety = 0.1\nsteps = " + std::to_string(g.steps) +
         "\nthermo_every = 10\nseed = " + std::to_string(g.seed) + "\n\n[domain]\nbox = [[0.0, " + g.side +
         "], [0.0, " + g.side + "], [0.0, " + g.side + "]]\nperiodic = [true, true, true]\ngravity = [0.0, 0.0, " +
         g.gravity_z + "]\n" + glass_material("6.3e10", "0.2") + hooke_contact("2.0e4", "5.714e3", "2.5e4", "1.0e3") +
         "\n[grains]\nmaterial = \"glass\"\n\n[grains.generate]\ncount = " + std::to_string(g.count) +
         "\nradius = { distribution = \"uniform\", min = 0.4e-3, max = 0.6e-3 }\nregion = \"box\"\n"
         "method = \"random-loose\"\nvelocity_rms = 3.0\n";
}

// 64 bonded grains (4 x 4 x 4 lattice, 2.1 mm spacing, every nearest-neighbour pair bonded at the
// start) in a closed box, before the walls (z walls at 0 and 0.0084 are the callers'): [run],
// [domain], the material, contact, [bond] and [grains] sections.
inline std::string bonded_block(long steps, int thermo_every, const std::string& gravity_z,
                                const std::string& strength) {
  return "\n[run]\ndt = 5.0e-6\nsteps = " + std::to_string(steps) + "\nthermo_every = " + std::to_string(thermo_every) +
         "\nseed = 3\n\n[domain]\nbox = [[-0.003, 0.012], [-0.003, 0.012], [-0.003, 0.012]]\n"
         "periodic = [false, false, false]\ngravity = [0.0, 0.0, " +
         gravity_z + "]\n" + glass_material() + hooke_contact("1.0e4", "2857.0", "200.0", "100.0") +
         parallel_bond(strength, "-2.5e-4") +
         "\n[grains]\ngenerate = { count = 64, radius = { distribution = \"uniform\", min = 0.95e-3, max = 1.05e-3 }, "
         "region = [[0.0, 0.0084], [0.0, 0.0084], [0.0, 0.0084]], method = \"lattice\", spacing = 2.1e-3, "
         "velocity_rms = 0.02 }\nmaterial = \"glass\"\n";
}

// Grains on a periodic simple-cubic lattice (spacing 2 mm, R = 0.98 mm: gaps 0.04 mm) filling
// the box [0, hi], bonded at the start with install_gap = -0.1 mm: exactly the nearest-neighbour
// pairs (3 per grain), some across the periodic boundaries; velocity_rms 0.5 m/s breaks some.
inline std::string bonded_lattice(long steps, int seed, const std::string& hi_x, const std::string& hi_y,
                                  const std::string& hi_z, int count) {
  return "\n[run]\ndt = \"auto\"\ndt_safety = 0.2\nsteps = " + std::to_string(steps) +
         "\nthermo_every = 50\nseed = " + std::to_string(seed) + "\n\n[domain]\nbox = [[0.0, " + hi_x + "], [0.0, " +
         hi_y + "], [0.0, " + hi_z + "]]\nperiodic = [true, true, true]\ngravity = [0.0, 0.0, 0.0]\n" +
         glass_material() + hooke_contact("1.0e4", "2857.0", "0.0", "0.0") + parallel_bond("1.0e5", "-1.0e-4") +
         "\n[grains]\ngenerate = { count = " + std::to_string(count) +
         ", radius = 0.98e-3, region = \"box\", method = \"lattice\", spacing = 2.0e-3, velocity_rms = 0.5 }\n"
         "material = \"glass\"\n";
}

}  // namespace kdem::test
