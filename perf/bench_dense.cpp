// kdem_bench_dense: the "dense" benchmark scene of ../shared/peers (docs/performance.md).
//
// The same grains as LAMMPS and LIGGGHTS (a LAMMPS data file made by
// ../shared/peers/make_data.sh: 1 mm spheres, 2500 kg/m^3, jammed periodic packing, phi 0.62),
// fully periodic box, no gravity, dt = 1e-5 s, skin = 1e-4 m, neighbour check every step.
// Laws:
//   hertz-mindlin  kdem's Hertz-Mindlin (E = 5e6 Pa, nu = 0.3, mu = 0.5, restitution 0.5):
//                  Hertz normal force from E*, incremental Mindlin shear force k_s = 8 G* a,
//                  Coulomb limit, restitution dashpots (the factory's hertz-mindlin-damped law,
//                  LIGGGHTS' hertz form; LAMMPS: pair_style granular hertz/material + damping
//                  tsuji + mindlin, tangential damping 0.9075 x normal = sqrt(4 G*/E*));
//   hertz-mindlin-undamped  the same without restitution (no dashpot: kdem's shm law);
//   hooke          LAMMPS gran/hooke/history semantics, with k_n, k_t chosen to match the
//                  Hertz-Mindlin stiffness at the reference overlap and gamma_n giving e = 0.5
//                  (values printed in the JSON and derived in docs/performance.md);
//   hertz          LAMMPS gran/hertz/history with k_n = (4/3) E* (same normal force as above).
//
// Without --data/--n it runs a tiny built-in lattice (the ctest smoke test, label "perf").
// Output: one line of JSON per case on stdout (JSON Lines); a readable summary on stderr.
#include <sys/resource.h>
#include <unistd.h>

#include <Kokkos_Core.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <unordered_map>
#include <vector>

#include "boundary/wall_factory.hpp"
#include "contact/bond_stage.hpp"
#include "contact/contact_factory.hpp"
#include "contact/contact_settings.hpp"
#include "contact/material.hpp"
#include "core/error.hpp"
#include "core/kdem_config.hpp"
#include "core/kdem_git_hash.hpp"
#include "core/simulation.hpp"
#include "perf/dense_scene.hpp"

namespace {

using kdem::real;

// ---- Peer scene constants (../shared/peers/in.dense.lmp) ---------------------------------------
constexpr real kYoungs = 5e6;  // Pa
constexpr real kPoisson = 0.3;
constexpr real kFriction = 0.5;
constexpr real kRestitution = 0.5;  // LAMMPS tsuji target (its input passes e' = 0.3666514)
constexpr real kDt = 1e-5;          // s
constexpr real kSkin = 1e-4;        // m
// Hooke: k_n = (4/3) E* sqrt(R* delta_ref), the secant Hertz stiffness of two 1 mm grains at the
// reference overlap (the same normal force there, so the packing keeps its overlaps and
// contacts); k_t / k_n = 8 G* / (2 E*) = 2 (1 - nu) / (2 - nu), Mindlin's ratio.
constexpr real kHookeDeltaRef = 2.2e-5;  // m: the mean overlap of the peer packing (measured)

// ---- Kernel timing through Kokkos' tool callbacks (no Kokkos Tools library needed) -------------
struct KernelTimes {
  std::vector<std::string> labels;
  std::unordered_map<std::string, std::uint32_t> index;
  std::vector<double> seconds;
  std::vector<long> calls;
  std::chrono::steady_clock::time_point start;
  bool fence = false;  // device backends: fence at each kernel end so the time is the kernel's
};
KernelTimes g_times;

void kernel_begin(const char* name, const std::uint32_t, std::uint64_t* kid) {
  auto it = g_times.index.find(name);
  std::uint32_t k;
  if (it == g_times.index.end()) {
    k = static_cast<std::uint32_t>(g_times.labels.size());
    g_times.index.emplace(name, k);
    g_times.labels.emplace_back(name);
    g_times.seconds.push_back(0);
    g_times.calls.push_back(0);
  } else {
    k = it->second;
  }
  *kid = k;
  g_times.start = std::chrono::steady_clock::now();
}

void kernel_end(const std::uint64_t kid) {
  if (g_times.fence) Kokkos::fence();
  const auto now = std::chrono::steady_clock::now();
  g_times.seconds[kid] += std::chrono::duration<double>(now - g_times.start).count();
  g_times.calls[kid] += 1;
}

void enable_kernel_timing(bool on) {
  namespace T = Kokkos::Tools::Experimental;
  T::set_begin_parallel_for_callback(on ? kernel_begin : nullptr);
  T::set_begin_parallel_reduce_callback(on ? kernel_begin : nullptr);
  T::set_begin_parallel_scan_callback(on ? kernel_begin : nullptr);
  T::set_end_parallel_for_callback(on ? kernel_end : nullptr);
  T::set_end_parallel_reduce_callback(on ? kernel_end : nullptr);
  T::set_end_parallel_scan_callback(on ? kernel_end : nullptr);
}

void reset_kernel_timing() {
  std::fill(g_times.seconds.begin(), g_times.seconds.end(), 0.0);
  std::fill(g_times.calls.begin(), g_times.calls.end(), 0L);
}

bool starts_with(const std::string& s, const char* p) { return s.rfind(p, 0) == 0; }

// Kernel label -> breakdown group.
std::string group_of(const std::string& label) {
  if (starts_with(label, "kdem::core::nlist")) return "neighbor_build";
  if (starts_with(label, "kdem::core::ghost") || starts_with(label, "kdem::core::wrap")) return "ghosts";
  if (starts_with(label, "kdem::core::pair_state")) return "history_remap";
  if (label == "kdem::contact::pair_gather") return "pair_gather";
  if (starts_with(label, "kdem::contact::pair_stats")) return "thermo";
  if (starts_with(label, "kdem::contact::pair_")) return "pair_force";
  if (starts_with(label, "kdem::contact::damping")) return "damping";
  if (starts_with(label, "kdem::boundary::wall")) return "walls";
  if (starts_with(label, "kdem::core::half_kick") || label == "kdem::core::drift" ||
      label == "kdem::core::kick_drift" || label == "kdem::core::zero_forces" || label == "kdem::core::group_motion")
    return "integrate";
  // Binning (core/binning.hpp: the neighbour list's and the spatial sort's) and the sort itself.
  if (starts_with(label, "kdem::core::bin_") || starts_with(label, "kdem::core::sort_")) return "bins_and_sort";
  return "other_kernels";
}

// ---- Memory ---------------------------------------------------------------------------------------
long peak_rss_bytes() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss * 1024L;  // Linux: kilobytes
}
double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + 1e-6 * u.ru_utime.tv_usec + u.ru_stime.tv_sec + 1e-6 * u.ru_stime.tv_usec;
}
double load_average() {
  std::ifstream f("/proc/loadavg");
  double l = -1;
  f >> l;
  return l;
}
long current_rss_bytes() {
  std::ifstream f("/proc/self/statm");
  long pages = 0, resident = 0;
  if (!(f >> pages >> resident)) return -1;
  return resident * sysconf(_SC_PAGESIZE);
}

// ---- Options -------------------------------------------------------------------------------------
struct Options {
  long n = 0;                   // 0: built-in lattice unless --data
  std::string data;             // LAMMPS data file
  std::string data_dir;         // where dense_<n>.data lives
  std::string scene = "dense";  // dense | settle (the peer scene whose data --n reads)
  std::vector<std::string> laws{"hooke"};
  long steps = -1, warm = -1;
  int lattice = 16;  // built-in scene: lattice^3 grains
  bool large = false;
  bool breakdown = true;
  real kn = 0, kt = -1;  // hooke overrides
  real damping_viscous = 0, damping_local = 0;
  int repeat = 1;
  long shuffle = 0;     // > 0: permute the grain order with this seed (locality study)
  bool bonded = false;  // bond every contact at setup (parallel bonds, see run_case)
};

[[noreturn]] void usage(int code) {
  std::fprintf(code == 0 ? stdout : stderr,
               "usage: kdem_bench_dense [--n N | --data FILE] [--data-dir DIR]\n"
               "                        [--law hooke|hertz-mindlin|hertz-mindlin-undamped|hertz|all]\n"
               "                        [--steps S] [--warm W] [--repeat R] [--large] [--lattice n]\n"
               "                        [--no-breakdown] [--kn K] [--kt K] [--damping-viscous C] [--damping-local A]\n"
               "                        [--shuffle SEED] [--bonded]\n"
               "                        [Kokkos options, e.g. --kokkos-threads=2]\n"
               "  --n N        read DIR/<scene>_N.data (make it with ../shared/peers/make_data.sh DIR)\n"
               "  --scene S    dense (periodic packing, default) or settle (loose lattice in a box of six\n"
               "               walls of the grains' material, gravity -z: ../shared/peers/in.settle.lmp)\n"
               "  --data-dir   default $KDEM_PEER_DATA, else ~/.cache/kdem/peers\n"
               "  --large      sweep N = 32768, 262144 x laws hooke, hertz-mindlin (peer data needed)\n"
               "  no --n/--data: built-in jittered lattice of n^3 grains (smoke test), 10 + 50 steps\n"
               "  defaults with peer data: --warm 200 --steps 1000 (as ../shared/peers/run.sh)\n"
               "Prints one JSON object per case and repeat on stdout.\n");
  std::exit(code);
}

Options parse(int argc, char** argv) {
  Options o;
  if (const char* e = std::getenv("KDEM_PEER_DATA"))
    o.data_dir = e;
  else if (const char* h = std::getenv("HOME"))
    o.data_dir = std::string(h) + "/.cache/kdem/peers";
  for (int a = 1; a < argc; ++a) {
    const std::string k = argv[a];
    auto val = [&]() -> std::string {
      if (a + 1 >= argc) {
        std::fprintf(stderr, "kdem_bench_dense: %s needs a value\n", k.c_str());
        usage(2);
      }
      return argv[++a];
    };
    auto num = [&](const std::string& s) {
      char* end = nullptr;
      const double v = std::strtod(s.c_str(), &end);
      if (end == s.c_str() || *end != 0) {
        std::fprintf(stderr, "kdem_bench_dense: %s: not a number: '%s'\n", k.c_str(), s.c_str());
        usage(2);
      }
      return v;
    };
    if (k == "--help" || k == "-h")
      usage(0);
    else if (k == "--n")
      o.n = static_cast<long>(num(val()));
    else if (k == "--data")
      o.data = val();
    else if (k == "--scene") {
      o.scene = val();
      if (o.scene != "dense" && o.scene != "settle") {
        std::fprintf(stderr, "kdem_bench_dense: --scene: dense or settle, not '%s'\n", o.scene.c_str());
        std::exit(2);
      }
    } else if (k == "--data-dir")
      o.data_dir = val();
    else if (k == "--law") {
      const std::string l = val();
      if (l == "all")
        o.laws = {"hooke", "hertz-mindlin"};
      else if (l == "hooke" || l == "hertz-mindlin" || l == "hertz-mindlin-undamped" || l == "hertz")
        o.laws = {l};
      else {
        std::fprintf(stderr, "kdem_bench_dense: --law: unknown law '%s'\n", l.c_str());
        usage(2);
      }
    } else if (k == "--steps")
      o.steps = static_cast<long>(num(val()));
    else if (k == "--warm")
      o.warm = static_cast<long>(num(val()));
    else if (k == "--repeat")
      o.repeat = std::max(1, static_cast<int>(num(val())));
    else if (k == "--lattice")
      o.lattice = static_cast<int>(num(val()));
    else if (k == "--large")
      o.large = true;
    else if (k == "--no-breakdown")
      o.breakdown = false;
    else if (k == "--shuffle")
      o.shuffle = static_cast<long>(num(val()));
    else if (k == "--bonded")
      o.bonded = true;
    else if (k == "--kn")
      o.kn = num(val());
    else if (k == "--kt")
      o.kt = num(val());
    else if (k == "--damping-viscous")
      o.damping_viscous = num(val());
    else if (k == "--damping-local")
      o.damping_local = num(val());
    else {
      std::fprintf(stderr, "kdem_bench_dense: unknown option '%s'\n", k.c_str());
      usage(2);
    }
  }
  return o;
}

// ---- Scenes --------------------------------------------------------------------------------------
using Grains = kdem::perf::DenseScene;
using kdem::perf::dense_from_lammps;
using kdem::perf::dense_lattice;

// Random permutation of the grain order (tags kept): what an unsorted input costs.
void shuffle_grains(kdem::GrainSet& g, std::uint64_t seed) {
  std::vector<std::size_t> perm(g.size());
  for (std::size_t i = 0; i < perm.size(); ++i) perm[i] = i;
  std::mt19937_64 rng(seed);
  std::shuffle(perm.begin(), perm.end(), rng);
  kdem::GrainSet out;
  out.resize(g.size());
  for (std::size_t i = 0; i < perm.size(); ++i) {
    const std::size_t k = perm[i];
    out.x[i] = g.x[k];
    out.y[i] = g.y[k];
    out.z[i] = g.z[k];
    out.radius[i] = g.radius[k];
    out.vx[i] = g.vx[k];
    out.vy[i] = g.vy[k];
    out.vz[i] = g.vz[k];
    out.wx[i] = g.wx[k];
    out.wy[i] = g.wy[k];
    out.wz[i] = g.wz[k];
    out.material[i] = g.material[k];
    out.tag[i] = g.tag[k];
  }
  g = std::move(out);
}

// ---- Law set-up ------------------------------------------------------------------------------------
struct LawSetup {
  kdem::ContactSettings contact;
  kdem::MaterialList materials;
  std::map<std::string, double> params;  // for the JSON
};

LawSetup make_law(const std::string& law, const Options& o, real radius, real density) {
  LawSetup s;
  kdem::Material m;
  m.name = "grain";
  m.density = density;
  m.youngs_modulus = kYoungs;
  m.poisson_ratio = kPoisson;
  m.friction = kFriction;
  m.restitution = kRestitution;
  s.materials = {m};
  // Pair quantities of two equal grains.
  const real E_star = kYoungs / (2 * (1 - kPoisson * kPoisson));
  const real G = kYoungs / (2 * (1 + kPoisson));
  const real G_star = G / (2 * (2 - kPoisson));
  const real R_star = radius / 2;
  const real mass = density * 4.0 / 3.0 * M_PI * radius * radius * radius;
  const real m_star = mass / 2;
  s.params["youngs_modulus"] = kYoungs;
  s.params["poisson_ratio"] = kPoisson;
  s.params["friction"] = kFriction;
  s.params["dt"] = kDt;
  s.params["skin"] = kSkin;
  if (law == "hertz-mindlin" || law == "hertz-mindlin-undamped") {
    s.contact.law = kdem::ContactLawKind::hertz_mindlin;
    if (law == "hertz-mindlin-undamped")
      s.materials[0].restitution = -1;  // no dashpots
    else
      s.params["restitution"] = kRestitution;
    s.params["E_star"] = E_star;
    s.params["G_star"] = G_star;
  } else if (law == "hooke") {
    s.contact.law = kdem::ContactLawKind::hooke;
    const real kn = o.kn > 0 ? o.kn : 4.0 / 3.0 * E_star * std::sqrt(R_star * kHookeDeltaRef);
    const real kt = o.kt >= 0 ? o.kt : kn * 2 * (1 - kPoisson) / (2 - kPoisson);
    // Linear spring-dashpot: e = exp(-pi beta / omega_d), beta = gamma_n / 2.
    const real w0 = std::sqrt(kn / m_star), le = std::log(kRestitution);
    const real gamma_n = 2 * (-le) * w0 / std::sqrt(M_PI * M_PI + le * le);
    s.contact.kn = kn;
    s.contact.kt = kt;
    s.contact.gamma_n = gamma_n;
    s.contact.gamma_t = 0.9075 * gamma_n;  // the peer input's tangential/normal damping ratio
    s.params["kn"] = kn;
    s.params["kt"] = kt;
    s.params["gamma_n"] = s.contact.gamma_n;
    s.params["gamma_t"] = s.contact.gamma_t;
    s.params["delta_ref"] = kHookeDeltaRef;
    s.params["restitution"] = kRestitution;
  } else {  // hertz: gran/hertz/history, F_n = kn delta sqrt(delta R*) with kn = (4/3) E*
    s.contact.law = kdem::ContactLawKind::hertz;
    const real kn = 4.0 / 3.0 * E_star;
    const real kt = 8 * G_star;  // F_t spring 8 G* sqrt(R* delta), as Mindlin's k_s
    // gamma_n from e at the reference overlap (gran/hertz/history scales it by sqrt(delta R*)).
    const real keff = 1.5 * kn * std::sqrt(R_star * kHookeDeltaRef);
    const real w0 = std::sqrt(keff / m_star), le = std::log(kRestitution);
    const real gamma_n = 2 * (-le) * w0 / std::sqrt(M_PI * M_PI + le * le) / std::sqrt(R_star * kHookeDeltaRef);
    s.contact.kn = kn;
    s.contact.kt = kt;
    s.contact.gamma_n = gamma_n;
    s.contact.gamma_t = 0.9075 * gamma_n;
    s.params["kn"] = kn;
    s.params["kt"] = kt;
    s.params["gamma_n"] = s.contact.gamma_n;
    s.params["gamma_t"] = s.contact.gamma_t;
  }
  return s;
}

// ---- Packing statistics (contacts and overlaps from the neighbour list) -------------------------
struct PackingStats {
  double contacts_per_grain = 0, mean_overlap = 0, max_overlap = 0;
};

PackingStats packing_stats(kdem::Simulation& sim) {
  using namespace kdem;
  const auto& p = sim.particles();
  const auto& nl = sim.neighbors();
  const auto x = p.x;
  const auto rad = p.radius;
  const auto offs = nl.offsets, nbrs = nl.neighbors;
  const int n_local = p.n_local;
  double c = 0, s = 0, mx = 0;
  Kokkos::parallel_reduce(
      "kdem::perf::packing_stats", Kokkos::RangePolicy<ExecSpace>(0, n_local),
      KOKKOS_LAMBDA(const int i, double& cc, double& ss) {
        for (int k = offs(i); k < offs(i + 1); ++k) {
          const int j = nbrs(k);
          const real dx = x(i, 0) - x(j, 0), dy = x(i, 1) - x(j, 1), dz = x(i, 2) - x(j, 2);
          const real ov = rad(i) + rad(j) - math::sqrt(dx * dx + dy * dy + dz * dz);
          if (ov > 0) {
            const double wgt = j < n_local ? 1.0 : 0.5;  // ghost pairs are listed by both owners
            cc += wgt;
            ss += wgt * ov;
          }
        }
      },
      c, s);
  Kokkos::parallel_reduce(
      "kdem::perf::packing_max", Kokkos::RangePolicy<ExecSpace>(0, n_local),
      KOKKOS_LAMBDA(const int i, double& m) {
        for (int k = offs(i); k < offs(i + 1); ++k) {
          const int j = nbrs(k);
          const real dx = x(i, 0) - x(j, 0), dy = x(i, 1) - x(j, 1), dz = x(i, 2) - x(j, 2);
          const real ov = rad(i) + rad(j) - math::sqrt(dx * dx + dy * dy + dz * dz);
          if (ov > m) m = ov;
        }
      },
      Kokkos::Max<double>(mx));
  PackingStats st;
  st.contacts_per_grain = n_local > 0 ? 2 * c / n_local : 0;
  st.mean_overlap = c > 0 ? s / c : 0;
  st.max_overlap = std::max(mx, 0.0);
  return st;
}

// ---- JSON ----------------------------------------------------------------------------------------
std::string jnum(double v) {
  if (!std::isfinite(v)) return "null";
  char b[64];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}
std::string jstr(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    if (static_cast<unsigned char>(c) < 0x20) continue;
    o += c;
  }
  return o + "\"";
}

struct CaseResult {
  std::string json;
};

// The benchmark's Simulation: the grains, the pair stage of `law` (bonded with --bonded), for
// the settle scene six fixed walls, and the damping options.
std::unique_ptr<kdem::Simulation> make_case_simulation(const Grains& g, const LawSetup& ls, const Options& o,
                                                       const kdem::RunSettings& run, kdem::real radius) {
  using namespace kdem;
  auto sim = std::make_unique<Simulation>(g.domain, run);
  load_grains(sim->particles(), g.grains, {g.density});
  // --bonded: every touching pair bonded at setup, the bond as stiff
  // as the Hooke-equivalent contact (kb_n A = (4/3) E* sqrt(R* delta_ref)), strengths so high
  // that nothing breaks, and a bond reach (sigma_c / kb_n) of half the skin.
  BondSettings bond;
  if (o.bonded) {
    const real E_star = kYoungs / (2 * (1 - kPoisson * kPoisson));
    const real k_ref = 4.0 / 3.0 * E_star * std::sqrt(0.5 * radius * kHookeDeltaRef);
    bond.normal_stiffness = k_ref / (M_PI * radius * radius);
    bond.shear_stiffness = bond.normal_stiffness;
    bond.tensile_strength = bond.normal_stiffness * 0.5 * kSkin;
    bond.shear_strength = 1e3 * bond.tensile_strength;
    bond.install_gap = 0;
  }
  sim->add_stage(make_pair_stage(ls.contact, ls.materials, o.bonded ? &bond : nullptr));
  if (g.scene == "settle") {
    // Six fixed walls on the box faces, of the grains' material (the peers' walls: LAMMPS'
    // E_wall is chosen so that its wall E* equals E / (2 (1 - nu^2)), kdem's and LIGGGHTS' rule).
    std::vector<WallSpec> walls;
    for (int axis = 0; axis < 3; ++axis)
      for (int side = 0; side < 2; ++side) {
        WallSpec w;
        w.axis = axis;
        w.side = side == 0 ? WallSide::lo : WallSide::hi;
        w.position = side == 0 ? g.domain.lo[axis] : g.domain.hi[axis];
        w.name = std::string(axis_name(axis)) + (side == 0 ? "lo" : "hi");
        w.material = 0;
        w.where = "kdem_bench_dense: wall " + w.name;
        walls.push_back(w);
      }
    sim->add_stage(make_wall_stage(ls.contact, ls.materials, walls));
  }
  if (o.bonded) sim->find_stage<BondedStage>()->install_at_next_rebuild(0, 0);
  DampingSettings damp;
  damp.viscous = o.damping_viscous;
  damp.local = o.damping_local;
  if (auto ds = make_damping_stage(damp)) sim->add_stage(std::move(ds));
  return sim;
}

// The kernel-time breakdown of the timed steps as JSON members: breakdown_seconds (grouped by
// label, the rest of the wall time as host_and_copies) and kernels (per label).
std::string breakdown_json(double wall) {
  std::ostringstream js;
  bool first = true;
  std::map<std::string, double> groups;
  double kernels = 0;
  for (std::size_t k = 0; k < g_times.labels.size(); ++k) {
    if (g_times.calls[k] == 0) continue;
    groups[group_of(g_times.labels[k])] += g_times.seconds[k];
    kernels += g_times.seconds[k];
  }
  groups["host_and_copies"] = wall - kernels;  // host code, deep copies, allocations
  js << ",\"breakdown_seconds\":{";
  for (auto& [k, v] : groups) {
    js << (first ? "" : ",") << jstr(k) << ":" << jnum(v);
    first = false;
  }
  js << "},\"kernels\":{";
  first = true;
  for (std::size_t k = 0; k < g_times.labels.size(); ++k) {
    if (g_times.calls[k] == 0) continue;
    js << (first ? "" : ",") << jstr(g_times.labels[k]) << ":{\"seconds\":" << jnum(g_times.seconds[k])
       << ",\"calls\":" << g_times.calls[k] << "}";
    first = false;
  }
  js << "}";
  return js.str();
}

std::string run_case(const Grains& g, const std::string& law, const Options& o, long warm, long steps,
                     int repeat_index) {
  using namespace kdem;
  const long rss0 = current_rss_bytes();
  kdem::RunSettings run;
  run.dt = kDt;
  run.skin = kSkin;
  run.steps = warm + steps;
  run.thermo_every = 0;
  const real radius = g.grains.size() ? g.grains.radius[0] : 5e-4;
  const LawSetup ls = make_law(law, o, radius, g.density);

  auto sim = make_case_simulation(g, ls, o, run, radius);
  const int n = sim->particles().n_local;
  std::string stages;
  for (auto& st : sim->stages()) stages += (stages.empty() ? "" : ",") + jstr(st->name());

  Kokkos::Timer setup_timer;
  sim->setup();
  Kokkos::fence();
  const double setup_s = setup_timer.seconds();
  const PackingStats st0 = packing_stats(*sim);
  const double ke0 = sim->kinetic_energy();

  sim->run(warm);
  Kokkos::fence();
  const double ke_warm = sim->kinetic_energy();
  const long rebuilds_before = sim->rebuild_count();

  reset_kernel_timing();
  enable_kernel_timing(o.breakdown);
  const double cpu0 = cpu_seconds(), load0 = load_average();
  Kokkos::Timer timer;
  sim->run(steps);
  Kokkos::fence();
  const double wall = timer.seconds();
  const double cpu = cpu_seconds() - cpu0;
  enable_kernel_timing(false);
  const long rebuilds = sim->rebuild_count() - rebuilds_before;

  const PackingStats st1 = packing_stats(*sim);
  const double ke1 = sim->kinetic_energy();
  const long rss1 = current_rss_bytes();
  const std::size_t mem = sim->memory_bytes();
  std::string mem_parts = "\"particles\":" + std::to_string(sim->particles().memory_bytes()) +
                          ",\"neighbor_list\":" + std::to_string(sim->neighbors().memory_bytes());
  for (auto& st : sim->stages()) mem_parts += "," + jstr(st->name()) + ":" + std::to_string(st->memory_bytes());
  const int pairs = sim->neighbors().n_pairs;
  const int ghosts = sim->particles().n_ghost;
  BondCounts bonds;
  if (auto* b = sim->find_stage<BondedStage>()) bonds = b->bond_counts(*sim);

  // Neighbour build alone, on the final state (the list is rebuilt to the same pairs).
  double build_s = -1;
  {
    const int reps = 3;
    Kokkos::Timer t;
    for (int r = 0; r < reps; ++r) {
      sim->request_rebuild();
      sim->step();
    }
    Kokkos::fence();
    build_s = t.seconds() / reps;  // one step including a forced rebuild
  }

  const double psps = wall > 0 ? static_cast<double>(n) * steps / wall : 0;
  std::ostringstream js;
  js << "{\"benchmark\":\"kdem_bench_dense\",\"scene\":" << jstr(g.scene) << ",\"source\":" << jstr(g.source)
     << ",\"law\":" << jstr(law) << ",\"bonded\":" << (o.bonded ? "true" : "false")
     << ",\"bonds_installed\":" << bonds.installed << ",\"bonds_intact\":" << bonds.intact
     << ",\"bonds_broken\":" << bonds.broken_total() << ",\"N\":" << n << ",\"stages\":[" << stages << "]"
     << ",\"shuffled\":" << (o.shuffle > 0 ? "true" : "false") << ",\"warm_steps\":" << warm << ",\"steps\":" << steps
     << ",\"repeat\":" << repeat_index << ",\"threads\":" << ExecSpace().concurrency()
     << ",\"backend\":" << jstr(ExecSpace::name()) << ",\"kokkos_version\":" << KOKKOS_VERSION
     << ",\"git_hash\":" << jstr(KDEM_GIT_HASH) << ",\"wall_seconds\":" << jnum(wall)
     << ",\"particle_steps_per_second\":" << jnum(psps)
     << ",\"ns_per_particle_step\":" << jnum(psps > 0 ? 1e9 / psps : 0) << ",\"cpu_seconds\":" << jnum(cpu)
     << ",\"cpu_utilisation\":" << jnum(wall > 0 ? cpu / (wall * ExecSpace().concurrency()) : 0)
     << ",\"load_average_before\":" << jnum(load0) << ",\"setup_seconds\":" << jnum(setup_s)
     << ",\"step_with_rebuild_seconds\":" << jnum(build_s) << ",\"rebuilds\":" << rebuilds
     << ",\"rebuilds_total\":" << sim->rebuild_count() << ",\"pairs\":" << pairs
     << ",\"pairs_per_grain\":" << jnum(n ? double(pairs) / n : 0) << ",\"ghosts\":" << ghosts
     << ",\"contacts_per_grain_start\":" << jnum(st0.contacts_per_grain)
     << ",\"contacts_per_grain_end\":" << jnum(st1.contacts_per_grain)
     << ",\"mean_overlap_start\":" << jnum(st0.mean_overlap) << ",\"mean_overlap_end\":" << jnum(st1.mean_overlap)
     << ",\"max_overlap_end\":" << jnum(st1.max_overlap) << ",\"kinetic_energy_start\":" << jnum(ke0)
     << ",\"kinetic_energy_after_warm\":" << jnum(ke_warm) << ",\"kinetic_energy_end\":" << jnum(ke1)
     << ",\"memory_bytes\":" << mem << ",\"memory_bytes_per_grain\":" << jnum(n ? double(mem) / n : 0)
     << ",\"memory_parts_bytes\":{" << mem_parts << "}"
     << ",\"rss_bytes\":" << rss1 << ",\"rss_growth_bytes_per_grain\":" << jnum(n ? double(rss1 - rss0) / n : 0)
     << ",\"peak_rss_bytes\":" << peak_rss_bytes()
     << ",\"peak_rss_bytes_per_grain\":" << jnum(n ? double(peak_rss_bytes()) / n : 0);
  js << ",\"params\":{";
  bool first = true;
  for (auto& [k, v] : ls.params) {
    js << (first ? "" : ",") << jstr(k) << ":" << jnum(v);
    first = false;
  }
  if (o.damping_viscous > 0 || o.damping_local > 0)
    js << ",\"damping_viscous\":" << jnum(o.damping_viscous) << ",\"damping_local\":" << jnum(o.damping_local);
  js << "}";
  if (o.breakdown) js << breakdown_json(wall);
  js << "}";

  std::fprintf(stderr,
               "kdem_bench_dense: %s %s N=%d threads=%d: %ld steps in %.3f s = %.4g particle-steps/s "
               "(%.1f ns/particle-step), %ld rebuilds, %.2f pairs and %.2f contacts per grain, "
               "%.0f B/grain (Simulation::memory_bytes)\n",
               g.scene.c_str(), law.c_str(), n, ExecSpace().concurrency(), steps, wall, psps, psps > 0 ? 1e9 / psps : 0,
               rebuilds, n ? double(pairs) / n : 0, st1.contacts_per_grain, n ? double(mem) / n : 0);
  return js.str();
}

int run_all(const Options& o) {
  struct Case {
    Grains grains;
    std::vector<std::string> laws;
  };
  std::vector<std::pair<std::string, long>> sources;  // (data file or "", lattice n)
  if (o.large) {
    for (long n : {32768L, 262144L})
      sources.emplace_back(o.data_dir + "/" + o.scene + "_" + std::to_string(n) + ".data", 0);
  } else if (!o.data.empty()) {
    sources.emplace_back(o.data, 0);
  } else if (o.n > 0) {
    sources.emplace_back(o.data_dir + "/" + o.scene + "_" + std::to_string(o.n) + ".data", 0);
  } else {
    sources.emplace_back("", o.lattice);
  }
  const std::vector<std::string> laws = o.large ? std::vector<std::string>{"hooke", "hertz-mindlin"} : o.laws;
  for (auto& [path, n_lattice] : sources) {
    if (!path.empty()) {
      std::ifstream probe(path);
      if (!probe)
        throw kdem::InputError(path +
                               ": no such peer data file; make it with "
                               "../shared/peers/make_data.sh " +
                               o.data_dir + " (needs LAMMPS: apt-get install --no-install-recommends lammps)");
    }
    Grains g = path.empty() ? dense_lattice(static_cast<int>(n_lattice)) : dense_from_lammps(path, o.scene);
    if (o.shuffle > 0) shuffle_grains(g.grains, static_cast<std::uint64_t>(o.shuffle));
    const bool peer = !path.empty();
    const long warm = o.warm >= 0 ? o.warm : (peer ? 200 : 10);
    const long steps = o.steps >= 0 ? o.steps : (peer ? 1000 : 50);
    for (const auto& law : laws)
      for (int r = 0; r < o.repeat; ++r) {
        const std::string js = run_case(g, law, o, warm, steps, r);
        std::printf("%s\n", js.c_str());
        std::fflush(stdout);
      }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Kokkos::initialize(argc, argv);
  int rc = 0;
  {
    // Device backends: fence at each kernel end so the breakdown times kernels, not launches.
    g_times.fence = !std::is_same<kdem::ExecSpace::memory_space, Kokkos::HostSpace>::value;
    try {
      const Options o = parse(argc, argv);
      rc = run_all(o);
    } catch (const kdem::InputError& e) {
      std::fprintf(stderr, "kdem_bench_dense: error: %s\n", e.what());
      rc = kdem::InputError::exit_code;
    } catch (const kdem::NumericalError& e) {
      std::fprintf(stderr, "kdem_bench_dense: numerical error: %s\n", e.what());
      rc = kdem::NumericalError::exit_code;
    }
  }
  Kokkos::finalize();
  return rc;
}
