// Error against run time for Hertzian impacts: sweeps the time step of undamped
// head-on impacts with the hertz-mindlin law and prints one CSV row per run:
//   case, dt, dt_over_rayleigh, steps_per_contact, err_force, err_overlap, err_duration,
//   wall_seconds, steps
// errors relative to the Hertz closed forms (PHYSICS.md; the duration against the exact
// integral 2.94328 delta_max / v0, since PHYSICS.md's rounded 2.868 coefficient is itself 9.2e-5
// low), wall_seconds = the stepping loop of the two-grain Simulation
// (tests/verification/impact_harness.hpp; host read-backs are no-ops on host backends).
// Cases: "glass-steel" (R 5 mm + 8 mm at 1.5 m/s), Chung & Ooi (2011) Test 1 "co1-glass" and
// "co1-limestone" (R 10 mm, +-10 m/s). Precision: kdem::real is double (a float build is a
// one-line change in core/types.hpp, not a run-time option), so only double is swept.
//
//   error_vs_runtime [--quick] [--csv FILE]      (plot: perf/plot_error_vs_runtime.py FILE)
#include <Kokkos_Core.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "contact/material_table.hpp"
#include "impact_harness.hpp"

using namespace kdem;
using namespace kdem::verification;

namespace {

Material material(const char* name, real E, real nu, real rho) {
  Material m;
  m.name = name;
  m.youngs_modulus = E;
  m.poisson_ratio = nu;
  m.density = rho;
  m.friction = 0.3;
  return m;
}

struct Case {
  std::string name;
  ImpactCase impact;
  HertzClosedForm exact;
  real rayleigh;
};

Case make_case(const std::string& name, Material a, Material b, real Ra, real Rb, real v0) {
  Case c;
  c.name = name;
  auto& ic = c.impact;
  ic.materials = {a, b};
  ic.contact.law = ContactLawKind::hertz_mindlin;
  ic.R1 = Ra;
  ic.R2 = Rb;
  ic.mat1 = 0;
  ic.mat2 = 1;
  ic.v1 = Vec3{0.5 * v0, 0, 0};
  ic.v2 = Vec3{-0.5 * v0, 0, 0};
  const real E_star = effective_youngs_modulus(a, b);
  const real ma = sphere_mass(a.density, Ra), mb = sphere_mass(b.density, Rb);
  c.exact = hertz_closed_form(E_star, Ra * Rb / (Ra + Rb), ma * mb / (ma + mb), v0);
  c.rayleigh = critical_time_step(ic.contact, ic.materials, std::min(Ra, Rb), std::min(ma, mb)).critical_dt;
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  std::string csv;
  for (int k = 1; k < argc; ++k) {
    if (!std::strcmp(argv[k], "--quick"))
      quick = true;
    else if (!std::strcmp(argv[k], "--csv") && k + 1 < argc)
      csv = argv[++k];
  }
  Kokkos::initialize(argc, argv);
  {
    const Material glass = material("glass", 48e9, 0.20, 2800);
    const Material steel = material("steel", 210e9, 0.30, 7800);
    const Material limestone = material("limestone", 20e9, 0.25, 2500);
    std::vector<Case> cases = {make_case("glass-steel", glass, steel, 0.005, 0.008, 1.5),
                               make_case("co1-glass", glass, glass, 0.01, 0.01, 20.0),
                               make_case("co1-limestone", limestone, limestone, 0.01, 0.01, 20.0)};
    std::vector<int> per_contact = {5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 10000};
    if (quick) per_contact = {10, 100, 1000};

    FILE* out = csv.empty() ? stdout : std::fopen(csv.c_str(), "w");
    if (!out) {
      std::perror(csv.c_str());
      return 1;
    }
    std::fprintf(out,
                 "case,dt,dt_over_rayleigh,steps_per_contact,err_force,err_overlap,"
                 "err_duration,wall_seconds,steps\n");
    for (const Case& c : cases) {
      for (const int n : per_contact) {
        ImpactCase ic = c.impact;
        ic.dt = c.exact.duration_exact / n;
        const ImpactResult r = run_impact(ic);
        const auto rel = [](double a, double b) { return std::abs(a - b) / b; };
        std::fprintf(out, "%s,%.6e,%.6e,%d,%.6e,%.6e,%.6e,%.6e,%ld\n", c.name.c_str(), ic.dt, ic.dt / c.rayleigh, n,
                     rel(r.peak_force, c.exact.peak_force), rel(r.peak_overlap, c.exact.peak_overlap),
                     r.separated ? rel(r.duration, c.exact.duration_exact) : 1.0, r.wall_seconds, r.steps);
        std::fflush(out);
      }
    }
    if (out != stdout) std::fclose(out);
  }
  Kokkos::finalize();
  return 0;
}
