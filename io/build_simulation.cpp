#include "io/build_simulation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

#include "boundary/membrane_stage.hpp"
#include "boundary/packing_measures.hpp"
#include "boundary/periodic_cell.hpp"
#include "boundary/sample_strain.hpp"
#include "boundary/sample_stress.hpp"
#include "boundary/sample_variables.hpp"
#include "boundary/scene_variables.hpp"
#include "boundary/user_columns.hpp"
#include "boundary/wall_factory.hpp"
#include "contact/bond_stage.hpp"
#include "contact/energy_audit_stage.hpp"
#include "core/error.hpp"
#include "core/math.hpp"
#include "io/bond_events.hpp"
#include "io/input_limits.hpp"
#include "io/number_format.hpp"

namespace kdem {

namespace {

std::string location_of(const Scene& s, const std::string& key) {
  auto it = s.locations.find(key);
  if (it != s.locations.end()) return it->second;
  return s.source_path.empty() ? std::string("scene") : s.source_path;
}

// Errors from the contact layer name the key but not the file: add it.
[[noreturn]] void rethrow_with_file(const Scene& s, const InputError& e, const char* key = "contact.law") {
  const std::string at = location_of(s, key);
  const std::string what = e.what();
  if (what.rfind(at + ":", 0) == 0) throw InputError(what);  // already names the file (and its line)
  throw InputError(at + ": " + what);
}

}  // namespace

BuildReport time_step_report(const Scene& scene) {
  BuildReport rep;
  const GrainSet& g = scene.grains;
  rep.grains = static_cast<long>(g.size());
  if (g.size() == 0) throw InputError(location_of(scene, "grains") + ": grains: the scene has no grains");
  rep.radius_min = std::numeric_limits<real>::infinity();
  rep.mass_min = std::numeric_limits<real>::infinity();
  for (std::size_t i = 0; i < g.size(); ++i) {
    const int m = g.material[i];
    if (m < 0 || m >= static_cast<int>(scene.materials.size()))
      throw InputError(location_of(scene, "grains") + ": grain " + std::to_string(i) + ": material index " +
                       std::to_string(m) + " out of range");
    const real r = g.radius[i];
    const real mass = scene.materials[static_cast<std::size_t>(m)].density * (4.0 / 3.0) * math::pi * r * r * r;
    rep.radius_min = std::min(rep.radius_min, r);
    rep.radius_max = std::max(rep.radius_max, r);
    rep.mass_min = std::min(rep.mass_min, mass);
    rep.mass_max = std::max(rep.mass_max, mass);
  }
  try {
    rep.critical = critical_time_step(scene.contact, scene.materials, rep.radius_min, rep.mass_min);
  } catch (const InputError& e) {
    rethrow_with_file(scene, e);
  }
  if (scene.bond) {
    // Bonds are usually far stiffer than contacts: the smaller of the two limits governs.
    BondTimeStep bt;
    try {
      bt = bond_critical_time_step(*scene.bond, rep.radius_min, rep.mass_min);
    } catch (const InputError& e) {
      rethrow_with_file(scene, e, "bond");
    }
    if (bt.critical_dt < rep.critical.critical_dt) {
      rep.critical.critical_dt = bt.critical_dt;
      rep.critical.basis = bt.basis;
    }
  }
  rep.dt_auto = scene.dt_auto;
  if (scene.dt_auto) {
    rep.dt = scene.dt_safety * rep.critical.critical_dt;
  } else {
    rep.dt = scene.run.dt;
    if (rep.dt > rep.critical.critical_dt) {
      if (!scene.force_dt)
        throw NumericalError(location_of(scene, "run.dt") + ": run.dt: " + format_double(rep.dt) +
                             " s is above the critical time step " + format_double(rep.critical.critical_dt) + " s (" +
                             rep.critical.basis + "); use dt = \"auto\" (dt_safety x critical, dt_safety = " +
                             format_double(scene.dt_safety) +
                             ") or a smaller dt, or force it with run.force_dt = true");
      rep.dt_above_critical = true;
      rep.notes.push_back("dt " + format_double(rep.dt) + " s is above the critical time step " +
                          format_double(rep.critical.critical_dt) + " s (forced by run.force_dt)");
    }
  }
  if (!(rep.dt > 0) || !std::isfinite(rep.dt))
    throw InputError(location_of(scene, "run.dt") + ": run.dt: the time step is not a positive number (" +
                     format_double(rep.dt) + ")");
  // A [[phase]] dt is held to the same limit (the laws and grains do not change between phases;
  // a phase's grow only makes grains heavier, which lengthens the critical step).
  for (const PhaseSpec& ph : scene.phases) {
    if (!ph.dt || !(*ph.dt > rep.critical.critical_dt)) continue;
    if (!scene.force_dt)
      throw NumericalError(ph.where + ".dt: " + format_double(*ph.dt) + " s (phase \"" + ph.name +
                           "\") is above the critical time step " + format_double(rep.critical.critical_dt) + " s (" +
                           rep.critical.basis + "); use a smaller dt, or force it with run.force_dt = true");
    rep.dt_above_critical = true;
    rep.notes.push_back("phase \"" + ph.name + "\" dt " + format_double(*ph.dt) +
                        " s is above the critical time step " + format_double(rep.critical.critical_dt) +
                        " s (forced by run.force_dt)");
  }
  return rep;
}

namespace {

// A sample (walls, a membrane or a periodic axis) gets the lab-test measures: its strain, its
// packing and contact network, and in a periodic cell without walls or membrane the average
// stress over the cell. Measures are not stages: the checkpoint's stage list is unchanged.
void add_sample_measures(const Scene& scene, Simulation& sim) {
  const bool bounded = !scene.walls.empty() || scene.membrane.has_value();
  const bool periodic = scene.domain.periodic[0] || scene.domain.periodic[1] || scene.domain.periodic[2];
  if (!bounded && !periodic) return;
  if (!bounded) sim.add_measure(make_sample_stress_stage());
  std::vector<int> translating;
  for (const WallSpec& w : scene.walls)
    if (w.motion.mode == WallMode::translate) translating.push_back(w.axis);
  if (translating.empty())
    for (const PhaseSpec& ph : scene.phases)
      for (const WallChange& wc : ph.walls)
        if (wc.set_motion && wc.motion.mode == WallMode::translate)
          for (const WallSpec& w : scene.walls)
            if (w.name == wc.wall) translating.push_back(w.axis);
  sim.add_measure(std::make_unique<SampleStrain>(choose_axial_axis(scene.sample_axial_axis, translating)));
  sim.add_measure(std::make_unique<PackingMeasures>());
  if (auto* walls = sim.find_stage<WallStageBase>()) walls->read_sample_variables(fill_sample_variables);
}

}  // namespace

std::unique_ptr<Simulation> build_simulation(const Scene& scene, BuildReport* report) {
  // The simulation state of every grain must fit before any of it is allocated (every rank
  // loads the whole grain set, then keeps its own).
  check_memory(static_cast<double>(scene.grains.size()) * state_bytes_per_grain,
               std::to_string(scene.grains.size()) + " grains (" + scene.grains_source + "): their simulation state");
  BuildReport rep = time_step_report(scene);
  RunSettings run = scene.run;
  run.dt = rep.dt;
  auto sim = std::make_unique<Simulation>(scene.domain, run);
  sim->set_scene_variables(scene.variables);

  std::vector<real> densities;
  for (const auto& m : scene.materials) densities.push_back(m.density);
  // A [[group]]'s prescribed velocity and spin hold from the start (SCENES.md: "held fixed each
  // step"): the grains get them before the initial forces, so the step-0 thermo row and those
  // forces (dashpots) see them, not the grain source's values. Later groups win, as in the steps.
  if (scene.groups.empty()) {
    load_grains(sim->particles(), scene.grains, densities);
  } else {
    GrainSet g = scene.grains;
    std::unordered_map<tag_t, std::size_t> row;
    for (std::size_t i = 0; i < g.size(); ++i) row[g.tag[i]] = i;
    for (const GroupSpec& gs : scene.groups) {
      const bool sv = gs.fixed || gs.velocity.has_value(), sw = gs.fixed || gs.angular_velocity.has_value();
      const Vec3 v = gs.velocity ? *gs.velocity : Vec3{0, 0, 0};
      const Vec3 w = gs.angular_velocity ? *gs.angular_velocity : Vec3{0, 0, 0};
      for (const tag_t t : gs.ids) {
        const auto it = row.find(t);
        if (it == row.end()) continue;  // the reader has checked the tags
        const std::size_t i = it->second;
        if (sv) g.vx[i] = v.x, g.vy[i] = v.y, g.vz[i] = v.z;
        if (sw) g.wx[i] = w.x, g.wy[i] = w.y, g.wz[i] = w.z;
      }
    }
    load_grains(sim->particles(), g, densities);
  }

  for (std::size_t k = 0; k < scene.groups.size(); ++k) {
    const GroupSpec& gs = scene.groups[k];
    GroupMotion gm = constant_group_motion(gs);
    gm.name = gs.name;
    sim->add_group(gm, gs.ids);  // the bit is the group's index
    // A driven velocity or displacement (boundary/group_drive.hpp): set from the first step on,
    // and at setup before the initial forces.
    if (gs.drive) group_drives(*sim).set(*sim, k, *gs.drive, gm);
  }

  // [periodic_cell]: before the pair stage (its apply() sets the images' velocities the contacts
  // read; post_drift moves the box, end_step measures the servo's stress).
  if (scene.periodic_cell) {
    // Global damping acts on lab-frame velocities, which hold the cell's streaming field: it
    // would resist the deformation itself (the contact laws' dashpots see relative velocities).
    // The box does work on the grains (the streaming field), which the audit has no term for.
    if (scene.run.energy_audit)
      throw InputError(location_of(scene, "run.energy_audit") +
                       ": run.energy_audit: not with [periodic_cell] (the deforming box does work on the grains "
                       "that the audit has no term for); set it to false");
    if (scene.damping)
      throw InputError(location_of(scene, "damping") +
                       ": damping: not with [periodic_cell] (global damping would act on the streaming velocity "
                       "of the deforming cell); damp through the contact law (contact.gamma_n, contact.gamma_t)");
    try {
      sim->add_stage(make_periodic_cell_stage(*scene.periodic_cell, *sim));
    } catch (const InputError& e) {
      rethrow_with_file(scene, e, "periodic_cell");
    }
  }
  try {
    sim->add_stage(
        make_pair_stage(scene.contact, scene.materials, scene.bond ? &*scene.bond : nullptr, scene.run.energy_audit));
  } catch (const InputError& e) {
    rethrow_with_file(scene, e);
  }
  if (scene.bond) {
    // [bond]: install at the first neighbour build (setup), or leave it to a [[phase]].
    auto* bonds = sim->find_stage<BondedStage>();
    std::uint32_t mask = 0;
    if (!scene.bond->install_group.empty()) {
      mask = sim->group_bit(scene.bond->install_group);
      if (mask == 0)
        throw InputError(location_of(scene, "bond.install_group") + ": bond.install_group: no [[group]] named \"" +
                         scene.bond->install_group + "\"");
    }
    if (scene.bond->install == BondInstallAt::start) bonds->install_at_start(scene.bond->install_gap, mask);
    attach_bond_event_log(*sim, scene.output.dir);
  }
  if (!scene.walls.empty()) {
    // Walls after the pair stage and before damping (local damping reads the force sum).
    try {
      sim->add_stage(
          make_wall_stage(scene.contact, scene.materials, scene.walls, scene.run.energy_audit, scene.variables));
    } catch (const InputError& e) {
      rethrow_with_file(scene, e, "wall");
    }
  }
  // [membrane]: after the walls, before damping (ARCHITECTURE.md step order).
  if (scene.membrane) sim->add_stage(make_membrane_stage(*scene.membrane));
  // Average stress of the sample (thermo columns stress_xx.. mean_stress, sample_volume).
  if (!scene.walls.empty() || scene.membrane) sim->add_stage(make_sample_stress_stage());
  if (scene.damping) {
    try {
      if (auto d = make_damping_stage(*scene.damping, scene.run.energy_audit)) sim->add_stage(std::move(d));
    } catch (const InputError& e) {
      rethrow_with_file(scene, e, "damping");
    }
  }
  // Energy audit: last, so that its thermo columns sum those of every stage before it.
  if (scene.run.energy_audit) sim->add_stage(std::make_unique<EnergyAuditStage>());
  add_sample_measures(scene, *sim);
  if (!scene.output.columns.empty()) {
    // The user columns read every column before them; `phase` is added by the phase runner.
    std::vector<std::string> builtin = sim->thermo_columns();
    if (!scene.phases.empty()) builtin.push_back("phase");
    sim->set_derived_columns(std::make_unique<UserColumns>(scene.output.columns, builtin, scene.variables));
  }
  if (!scene.variables.empty()) {
    // A [variables] name must not shadow a thermo column or a clock variable (dt, phase_time,
    // phase_step), whether or not an expression of this scene reads it; the wall stage has
    // refused its own names already.
    ExpressionVariables builtin;
    for (const std::string& c : sim->thermo_columns()) builtin.define(c);
    for (const char* c : {"phase", "dt", "phase_time", "phase_step"}) builtin.define(c);
    define_scene_variables(builtin, scene.variables,
                           "the scene's expressions (a thermo column, dt, phase_time or phase_step)");
  }
  if (report) *report = rep;
  return sim;
}

}  // namespace kdem
