#include "boundary/periodic_cell.hpp"

#include "boundary/sample_strain.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "contact/bond_book.hpp"
#include "contact/bond_moment.hpp"
#include "contact/contact_network.hpp"
#include "core/error.hpp"

namespace kdem {

namespace {

const char* axis_letter(int a) { return a == 0 ? "x" : (a == 1 ? "y" : "z"); }

std::string fmt(double v) {
  std::ostringstream o;
  o.precision(6);
  o << v;
  return o.str();
}

std::string at(const std::string& where, const std::string& fallback) { return where.empty() ? fallback : where; }

}  // namespace

PeriodicCellStage::PeriodicCellStage(const PeriodicCellSettings& s, Simulation& sim) : sim_(sim), spec_(s) {
  const DomainSettings& ds = sim.domain().settings();
  for (const char* g : {"time", "step", "dt"}) var_slots_.push_back(vars_.define(g));
  for (const char* f : {"cell_length_", "cell_strain_"})
    for (int a = 0; a < 3; ++a) var_slots_.push_back(vars_.define(std::string(f) + axis_letter(a)));
  bool any = false;
  for (int a = 0; a < 3; ++a) {
    const CellAxisSpec& ax = spec_.axis[a];
    if (ax.mode == CellControl::fixed) continue;
    any = true;
    if (!ds.periodic[a])
      throw InputError(at(ax.where, spec_.where) + ": the axis " + axis_letter(a) +
                       " is not periodic (domain.periodic): only a periodic axis of the cell can deform; make it "
                       "periodic or drop periodic_cell." +
                       axis_letter(a));
  }
  if (!any) throw InputError(spec_.where + ": no axis is controlled (give x, y or z)");
  if (sim.comm().parallel())
    throw InputError(spec_.where +
                     ": a deforming periodic cell runs on one rank only (the decomposition does "
                     "not follow the box yet); run this scene with one rank");
  for (int a = 0; a < 3; ++a) set_control(a, spec_.axis[a]);
}

void PeriodicCellStage::set_control(int a, const CellAxisSpec& ax) {
  spec_.axis[a] = ax;
  rate_expr_[a] = Expression();
  stress_expr_[a] = Expression();
  const std::string key = std::string("periodic_cell.") + axis_letter(a);
  if (ax.mode == CellControl::strain_rate)
    rate_expr_[a] = Expression(ax.strain_rate, at(ax.rate_at, key + ".strain_rate"), vars_);
  if (ax.mode == CellControl::stress) {
    stress_expr_[a] = Expression(ax.stress, at(ax.stress_at, key + ".stress"), vars_);
    if (!(ax.max_strain_rate > 0))
      throw InputError(at(ax.max_rate_at, key + ".max_strain_rate") + ": must be > 0 (1/s)");
    if (ax.gain_auto && !(ax.alpha > 0 && ax.alpha <= 1))
      throw InputError(at(ax.where, key) + ".alpha: must lie in (0, 1]");
    if (!ax.gain_auto && !(ax.gain > 0)) throw InputError(at(ax.where, key) + ".gain: must be > 0 (1/(Pa s))");
  }
  // Later (a [[phase]]): the new control's rate limit and start values are checked now.
  if (attached_) {
    update_variables(sim_);
    check_rate(sim_, a, ax.mode == CellControl::strain_rate ? rate_expr_[a].eval() : 0, true);
  }
}

real PeriodicCellStage::strain_rate(int a) const { return ldot_[a] / sim_.domain().length(a); }

void PeriodicCellStage::update_variables(const Simulation& sim) {
  const Domain& d = sim.domain();
  *var_slots_[0] = sim.time();
  *var_slots_[1] = static_cast<double>(sim.current_step());
  *var_slots_[2] = sim.dt();
  for (int a = 0; a < 3; ++a) {
    *var_slots_[3 + a] = d.length(a);
    *var_slots_[6 + a] = (l0_[a] - d.length(a)) / l0_[a];
  }
}

void PeriodicCellStage::check_rate(const Simulation& sim, int a, real rate, bool at_setup) const {
  const CellAxisSpec& ax = spec_.axis[a];
  const std::string key = std::string("periodic_cell.") + axis_letter(a);
  real r = rate;
  std::string where = at(ax.rate_at, key + ".strain_rate");
  if (ax.mode == CellControl::stress) {
    r = ax.max_strain_rate;
    where = at(ax.max_rate_at, key + ".max_strain_rate");
  }
  if (at_setup && ax.mode == CellControl::stress) {
    const real t = stress_expr_[a].eval();
    if (!(t > 0))
      throw InputError(
          at(ax.stress_at, key + ".stress") + ": the target stress is " + fmt(t) +
          " Pa at the start; it must be > 0 (compression positive: the cell's grains cannot hold a tension)");
  }
  const real step = std::abs(r) * sim.domain().length(a) * sim.dt();
  const real limit = cell_step_skin_fraction * sim.skin();
  if (step > limit) {
    std::ostringstream o;
    o << where << ": the strain rate " << fmt(r) << " 1/s changes the box by " << fmt(step) << " m per step ("
      << fmt(std::abs(r)) << " x L " << fmt(sim.domain().length(a)) << " x dt " << fmt(sim.dt()) << "), more than "
      << cell_step_skin_fraction << " x the skin " << fmt(sim.skin()) << "; lower the rate or dt, or enlarge run.skin";
    if (at_setup) throw InputError(o.str());
    throw NumericalError("step " + std::to_string(sim.current_step()) + ": " + o.str());
  }
}

void PeriodicCellStage::attach(Simulation& sim) {
  attached_ = true;
  xpre_col_ = sim.particles().add_aux("cell:x_pre", 3);
  for (int a = 0; a < 3; ++a) l0_[a] = sim.domain().length(a);
  update_variables(sim);
  for (int a = 0; a < 3; ++a) {
    if (spec_.axis[a].mode == CellControl::fixed) continue;
    check_rate(sim, a, spec_.axis[a].mode == CellControl::strain_rate ? rate_expr_[a].eval() : 0, true);
  }
}

void PeriodicCellStage::on_rebuild(Simulation& sim) {
  if (!attached_) attach(sim);
  for (int a = 0; a < 3; ++a) length_at_build_[a] = sim.domain().length(a);
  const int n = sim.particles().n_total();
  if (static_cast<int>(saved_.extent(0)) < n)
    saved_ = Kokkos::View<real*, MemSpace>(
        Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::boundary::cell_saved_x"), n + n / 4 + 16);
  fix_wrapped(sim);
}

void PeriodicCellStage::fix_wrapped(Simulation& sim) {
  if (ldot_[0] == 0 && ldot_[1] == 0 && ldot_[2] == 0) return;
  Particles& p = sim.particles();
  const auto x = p.x, v = p.v;
  const auto aux = p.aux;
  const int col = xpre_col_;
  Kokkos::Array<real, 3> ld, half;
  for (int a = 0; a < 3; ++a) {
    ld[a] = ldot_[a];
    half[a] = 0.5 * sim.domain().length(a);
  }
  int wrapped = 0;
  // x_pre - x = +L: the grain left through hi and came back at lo, where the field is Ldot
  // slower; -L: the other way.
  Kokkos::parallel_reduce(
      "kdem::boundary::cell_wrap_velocity", Kokkos::RangePolicy<ExecSpace>(0, p.n_local),
      KOKKOS_LAMBDA(const int i, int& count) {
        for (int a = 0; a < 3; ++a) {
          const real jump = aux(i, col + a) - x(i, a);
          if (jump > half[a]) {
            v(i, a) -= ld[a];
            ++count;
          } else if (jump < -half[a]) {
            v(i, a) += ld[a];
            ++count;
          }
          aux(i, col + a) = x(i, a);  // a second rebuild before the next drift finds no jump
        }
      },
      wrapped);
  // The images were copied from the velocities before the fix.
  if (wrapped > 0) sim.domain().update_ghosts(p);
}

void PeriodicCellStage::apply(Simulation& sim) { image_velocities(sim); }

void PeriodicCellStage::image_velocities(Simulation& sim) {
  if (ldot_[0] == 0 && ldot_[1] == 0 && ldot_[2] == 0) return;
  if (sim.particles().n_ghost == 0) return;
  // By the image's shift, not its position: between rebuilds a grain may lie beyond a face
  // (wrapped at the next rebuild), its image then inside the box.
  Kokkos::Array<real, 3> ld;
  for (int a = 0; a < 3; ++a) ld[a] = ldot_[a];
  sim.domain().shift_image_velocities(sim.particles(), ld);
}

real PeriodicCellStage::control_rate(const Simulation& sim, int a) {
  const CellAxisSpec& ax = spec_.axis[a];
  const std::string key = std::string("periodic_cell.") + axis_letter(a);
  switch (ax.mode) {
    case CellControl::fixed: return 0;
    case CellControl::strain_rate: {
      const real r = rate_expr_[a].eval();
      if (!std::isfinite(r))
        throw NumericalError("step " + std::to_string(sim.current_step()) + ": " +
                             at(ax.rate_at, key + ".strain_rate") + " evaluates to " + fmt(r));
      check_rate(sim, a, r, false);
      return r;
    }
    case CellControl::stress: {
      const real t = stress_expr_[a].eval();
      if (!std::isfinite(t))
        throw NumericalError("step " + std::to_string(sim.current_step()) + ": " + at(ax.stress_at, key + ".stress") +
                             ": the target stress is " + fmt(t));
      target_[a] = t;
      const real err = sigma_[a] - t;  // > 0: too much compression, the box grows
      real r;
      if (ax.gain_auto)
        r = stiff_[a] > 0 ? ax.alpha / (stiff_[a] * sim.dt() + visc_[a]) * err
                          : (err > 0 ? ax.max_strain_rate : -ax.max_strain_rate);
      else
        r = ax.gain * err;
      if (err == 0) r = 0;
      return std::clamp(r, -ax.max_strain_rate, ax.max_strain_rate);
    }
  }
  return 0;
}

void PeriodicCellStage::measure(Simulation& sim) {
  const bool first = !measured_;
  measured_ = true;
  std::array<double, 9> local{};
  const auto* src = sim.find_stage<ContactMomentSource>();
  if (src) local = src->contact_moment(sim);
  std::vector<double> m(local.begin(), local.end());
  if (const auto* bonds = sim.find_stage<BondBook>()) {
    const std::array<double, 9> b = bond_moment(*bonds, sim);
    for (int c = 0; c < 9; ++c) m[c] += b[c];
  }
  sim.comm().sum_in_place(m);
  const Domain& d = sim.domain();
  const double v = d.length(0) * d.length(1) * d.length(2);
  for (int a = 0; a < 3; ++a) sigma_[a] = m[4 * a] / v;
  if (src && (first || sim.current_step() % stiffness_every == 0)) measure_stiffness(sim, local);
}

void PeriodicCellStage::measure_stiffness(Simulation& sim, const std::array<double, 9>& m0) {
  const auto* src = sim.find_stage<ContactMomentSource>();
  Particles& p = sim.particles();
  const auto x = p.x, v = p.v;
  const auto saved = saved_;
  const int n = p.n_total();
  const real e = 1e-9;           // probe strain
  const real ev = e / sim.dt();  // probe strain rate, 1/s: the strain e in one step
  const Domain& d = sim.domain();
  const double vol = d.length(0) * d.length(1) * d.length(2);
  for (int a = 0; a < 3; ++a) {
    if (spec_.axis[a].mode != CellControl::stress) continue;
    const real c = 0.5 * (d.settings().lo[a] + d.settings().hi[a]);
    // Scale every grain and image about the centre along a (consistent images), measure, restore.
    Kokkos::parallel_for(
        "kdem::boundary::cell_probe_strain", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(const int i) {
          saved(i) = x(i, a);
          x(i, a) = c + (1 + e) * (x(i, a) - c);
        });
    const std::array<double, 9> m1 = src->contact_moment(sim);
    Kokkos::parallel_for(
        "kdem::boundary::cell_probe_restore", Kokkos::RangePolicy<ExecSpace>(0, n),
        KOKKOS_LAMBDA(const int i) { x(i, a) = saved(i); });
    // The same with an affine velocity ev (x_a - c_a) added (the dashpots' response).
    Kokkos::parallel_for(
        "kdem::boundary::cell_probe_rate", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(const int i) {
          saved(i) = v(i, a);
          v(i, a) += ev * (x(i, a) - c);
        });
    const std::array<double, 9> m2 = src->contact_moment(sim);
    Kokkos::parallel_for(
        "kdem::boundary::cell_probe_restore_rate", Kokkos::RangePolicy<ExecSpace>(0, n),
        KOKKOS_LAMBDA(const int i) { v(i, a) = saved(i); });
    // sigma_aa = M_aa / V and V scales with (1 + e): d(sigma_aa)/de = (dM_aa/de - M_aa) / V, the
    // springs' response, negative (an extension unloads); C_a is its magnitude. The dashpots:
    // eta_a = -d(sigma_aa)/d(eps_dot_a) = -(dM_aa/d ev) / V.
    std::vector<double> dm = {(m1[4 * a] - m0[4 * a]) / e - m0[4 * a], (m2[4 * a] - m0[4 * a]) / ev};
    sim.comm().sum_in_place(dm);
    stiff_[a] = std::max(0.0, -dm[0] / vol);
    visc_[a] = std::max(0.0, -dm[1] / vol);
  }
}

void PeriodicCellStage::post_drift(Simulation& sim) {
  Domain& dom = sim.domain();
  DomainSettings& box = dom.settings();
  const real dt = sim.dt();
  // The box drifts with the rate the grains' streaming field had in this drift.
  std::array<real, 3> old_rate{}, new_rate{}, ldot_new{};
  for (int a = 0; a < 3; ++a) {
    old_rate[a] = ldot_[a] / dom.length(a);
    box.lo[a] -= 0.5 * dt * ldot_[a];
    box.hi[a] += 0.5 * dt * ldot_[a];
  }
  if (spec_.any_stress() && !measured_) measure(sim);
  update_variables(sim);
  for (int a = 0; a < 3; ++a) {
    new_rate[a] = control_rate(sim, a);
    ldot_new[a] = new_rate[a] * dom.length(a);
  }
  const real moved2 = affine_kick(sim, old_rate, new_rate);
  ldot_ = ldot_new;
  const real width = sim.interaction_width();
  real change2 = 0;
  for (int a = 0; a < 3; ++a) {
    change2 += (dom.length(a) - length_at_build_[a]) * (dom.length(a) - length_at_build_[a]);
    if (dom.length(a) < 2 * width) {
      std::ostringstream o;
      o << "step " << sim.current_step() << ": the periodic cell shrank to " << fmt(dom.length(a)) << " along "
        << axis_letter(a) << ", below twice the interaction width " << fmt(width)
        << " (2 R_max + skin): the periodic images would overlap their grains (periodic_cell." << axis_letter(a) << ")";
      throw NumericalError(o.str());
    }
  }
  // Both displacements and the change of L within the skin for a pair across a face.
  if (std::sqrt(moved2) + 0.5 * std::sqrt(change2) > 0.5 * sim.skin()) sim.request_rebuild();
}

real PeriodicCellStage::affine_kick(Simulation& sim, const std::array<real, 3>& old_rate,
                                    const std::array<real, 3>& new_rate) {
  Particles& p = sim.particles();
  const auto x = p.x, v = p.v, x0 = p.x_at_build;
  const auto aux = p.aux;
  const int col = xpre_col_;
  const real dt = sim.dt();
  const auto& ds = sim.domain().settings();
  Kokkos::Array<real, 3> c, r0, r1;
  for (int a = 0; a < 3; ++a) {
    c[a] = 0.5 * (ds.lo[a] + ds.hi[a]);
    r0[a] = old_rate[a];
    r1[a] = new_rate[a];
  }
  real moved2 = 0;
  Kokkos::parallel_reduce(
      "kdem::boundary::cell_affine_kick", Kokkos::RangePolicy<ExecSpace>(0, p.n_local),
      KOKKOS_LAMBDA(const int i, real& m) {
        real d2 = 0;
        for (int a = 0; a < 3; ++a) {
          const real xa = x(i, a) - c[a];
          v(i, a) += r1[a] * xa - r0[a] * (xa - dt * v(i, a));
          aux(i, col + a) = x(i, a);
          d2 += (x(i, a) - x0(i, a)) * (x(i, a) - x0(i, a));
        }
        if (d2 > m) m = d2;
      },
      Kokkos::Max<real>(moved2));
  return moved2;
}

void PeriodicCellStage::end_step(Simulation& sim) {
  if (spec_.any_stress()) measure(sim);
}

std::vector<std::string> PeriodicCellStage::thermo_columns() const {
  std::vector<std::string> c;
  for (const char* f : {"cell_length_", "cell_strain_", "cell_strain_rate_", "cell_target_stress_"})
    for (int a = 0; a < 3; ++a) c.push_back(std::string(f) + axis_letter(a));
  return c;
}

void PeriodicCellStage::thermo_values(Simulation& sim, ThermoValues& row) {
  // Simulation::thermo_values refreshed the ghosts from their sources: the later columns (the
  // stress measure) want the images' velocities.
  image_velocities(sim);
  const Domain& d = sim.domain();
  for (int a = 0; a < 3; ++a) row.emplace_back(std::string("cell_length_") + axis_letter(a), d.length(a));
  for (int a = 0; a < 3; ++a)
    row.emplace_back(std::string("cell_strain_") + axis_letter(a), (l0_[a] - d.length(a)) / l0_[a]);
  for (int a = 0; a < 3; ++a) row.emplace_back(std::string("cell_strain_rate_") + axis_letter(a), strain_rate(a));
  for (int a = 0; a < 3; ++a)
    row.emplace_back(std::string("cell_target_stress_") + axis_letter(a),
                     spec_.axis[a].mode == CellControl::stress ? target_[a] : 0.0);
}

void PeriodicCellStage::save_state(StateWriter& w) const {
  const auto vec = [](const std::array<real, 3>& a) { return std::vector<double>(a.begin(), a.end()); };
  w.write("length_rate", vec(ldot_));
  w.write("reference_length", vec(l0_));
  w.write("stress", vec(sigma_));
  w.write("stiffness", vec(stiff_));
  w.write("viscosity", vec(visc_));
  w.write("target", vec(target_));
  w.write("length_at_build", vec(length_at_build_));
  w.attribute("measured", static_cast<std::int64_t>(measured_ ? 1 : 0));
  // The sample strains' references (strain_x.. columns measure the box too).
  if (const SampleStrain* st = sim_.find_measure<SampleStrain>()) st->save_references(w);
}

void PeriodicCellStage::load_state(StateReader& r) {
  const auto get = [&](const std::string& n, std::array<real, 3>& out) {
    const std::vector<double> v = r.read_doubles(n);
    if (v.size() != 3) throw InputError("periodic_cell checkpoint state: " + n + " must hold 3 values");
    for (int a = 0; a < 3; ++a) out[a] = v[a];
  };
  get("length_rate", ldot_);
  get("reference_length", l0_);
  get("stress", sigma_);
  get("stiffness", stiff_);
  get("viscosity", visc_);
  get("target", target_);
  measured_ = r.attribute_int("measured") != 0;
  const std::vector<double> lb = r.read_doubles("length_at_build");
  if (lb.size() != 3) throw InputError("periodic_cell checkpoint state: length_at_build must hold 3 values");
  for (int a = 0; a < 3; ++a) length_at_build_[a] = lb[a];
  if (SampleStrain* st = sim_.find_measure<SampleStrain>()) st->load_references(r);
}

std::unique_ptr<PeriodicCellStage> make_periodic_cell_stage(const PeriodicCellSettings& s, Simulation& sim) {
  return std::make_unique<PeriodicCellStage>(s, sim);
}

}  // namespace kdem
