#include "boundary/wall_stage.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <sstream>

#include "boundary/expression_name.hpp"
#include "boundary/sample_variables.hpp"
#include "boundary/scene_variables.hpp"
#include "core/error.hpp"

namespace kdem {

void reduce_wall_sums_over_ranks(const Simulation& sim, std::vector<double>& sums) { sim.comm().sum_in_place(sums); }

namespace {

std::string fmt(double v) {
  std::ostringstream o;
  o.precision(6);
  o << v;
  return o.str();
}

real inward_sign(const WallSpec& s) { return s.side == WallSide::lo ? real(1) : real(-1); }

// The walls as a kernel captures them.
struct WallGeomSet {
  WallGeom w[max_walls];
};

// Rebuild c: the owned grains with a wall closer than `margin` beyond their radius
// (r - R < margin), each with those walls. The histories of the other grain-wall pairs are
// zeroed here, as the per-step kernel zeroes those of pairs out of contact (none of them can be
// in contact until the list is next rebuilt, WallStageBase::refresh_candidates).
void find_wall_candidates(const Particles& p, const WallGeom* geoms, int n_walls, int H, real margin,
                          WallCandidates& c) {
  const int n = p.n_local;
  if (static_cast<int>(c.mask.extent(0)) < n)
    c.mask =
        IntView(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::boundary::wall_candidate_mask"), n + n / 8 + 16);
  WallGeomSet gs;
  for (int k = 0; k < n_walls; ++k) gs.w[k] = geoms[k];
  const auto x = p.x;
  const auto radius = p.radius;
  const auto aux = p.aux;
  const auto mask = c.mask;
  // Packed count: (candidate grains << 32) + slots (at most max_walls per grain).
  std::int64_t total = 0;
  Kokkos::parallel_reduce(
      "kdem::boundary::wall_candidates_mark", Kokkos::RangePolicy<ExecSpace>(0, n),
      KOKKOS_LAMBDA(const int i, std::int64_t& t) {
        const real ri = radius(i);
        int m = 0, walls = 0;
        for (int k = 0; k < n_walls; ++k) {
          const WallGeom& wg = gs.w[k];
          const real r = wg.sign * (x(i, wg.axis) - wg.position);
          if (r - ri < margin) {
            m |= 1 << k;
            ++walls;
          } else {
            for (int e = 0; e < H; ++e)
              if (aux(i, wg.hist_col + e) != real(0)) aux(i, wg.hist_col + e) = real(0);
          }
        }
        mask(i) = m;
        if (m != 0) t += (std::int64_t(1) << 32) + walls;
      },
      total);
  const int n_grains = static_cast<int>(total >> 32), n_slots = static_cast<int>(total & 0xffffffffLL);
  if (static_cast<int>(c.first_slot.extent(0)) < n_grains + 1) {  // (also with no candidate: first_slot(0) is set)
    const int cap = n_grains + n_grains / 4 + 16;
    c.grain = IntView(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::boundary::wall_candidates"), cap);
    c.first_slot =
        IntView(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::boundary::wall_candidate_slots"), cap + 1);
  }
  if (static_cast<int>(c.slot_wall.extent(0)) < n_slots)
    c.slot_wall = IntView(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::boundary::wall_candidate_walls"),
                          n_slots + n_slots / 4 + 16);
  const auto grain = c.grain, first_slot = c.first_slot, slot_wall = c.slot_wall;
  Kokkos::parallel_scan(
      "kdem::boundary::wall_candidates_fill", Kokkos::RangePolicy<ExecSpace>(0, n),
      KOKKOS_LAMBDA(const int i, std::int64_t& sum, const bool final) {
        const int m = mask(i);
        if (m == 0) return;
        int walls = 0;
        for (int k = 0; k < n_walls; ++k)
          if ((m >> k) & 1) {
            if (final) slot_wall(static_cast<int>(sum & 0xffffffffLL) + walls) = k;
            ++walls;
          }
        if (final) {
          grain(static_cast<int>(sum >> 32)) = i;
          first_slot(static_cast<int>(sum >> 32)) = static_cast<int>(sum & 0xffffffffLL);
        }
        sum += (std::int64_t(1) << 32) + walls;
      });
  Kokkos::deep_copy(Kokkos::subview(first_slot, n_grains), n_slots);
  c.n_grains = n_grains;
  c.n_slots = n_slots;
  ++c.generation;
}

const char* const per_wall_fields[] = {"position", "pos",     "velocity", "vel",  "force",     "force_x",
                                       "force_y",  "force_z", "stress",   "area", "stiffness", "contacts"};

}  // namespace

WallStageBase::WallStageBase(std::vector<WallSpec> walls, bool energy_audit, const SceneVariables& scene_vars)
    : audit_(energy_audit) {
  if (walls.size() > static_cast<std::size_t>(max_walls))
    throw InputError((walls.empty() ? std::string("wall") : walls.back().where) + ": at most " +
                     std::to_string(max_walls) + " walls are supported, got " + std::to_string(walls.size()));
  // Every variable exists before any expression is compiled, so targets may read any wall.
  for (const char* g : {"time", "step", "dt", "phase_time", "phase_step", "mean_wall_stress", "volumetric_strain"})
    global_vars_.push_back(vars_.define(g));
  for (const std::string& n : sample_variable_names()) vars_.define(n);
  walls_.resize(walls.size());
  for (std::size_t k = 0; k < walls.size(); ++k) {
    const WallSpec& s = walls[k];
    if (!is_expression_name(s.name))
      throw InputError(s.where + ".name: \"" + s.name +
                       "\" is not a valid wall name (letters, digits and '_', not starting with a digit)");
    for (std::size_t j = 0; j < k; ++j)
      if (walls[j].name == s.name) throw InputError(s.where + ".name: wall \"" + s.name + "\" is defined twice");
    if (s.axis < 0 || s.axis > 2) throw InputError(s.where + ".axis: must be x, y or z");
    walls_[k].spec = s;
    walls_[k].position = s.position;
    if (s.motion.mode == WallMode::translate) walls_[k].velocity = s.motion.velocity;
    wall_vars_.emplace_back();
    for (const char* f : per_wall_fields) wall_vars_.back().push_back(vars_.define(s.name + "_" + f));
  }
  define_scene_variables(vars_, scene_vars, "the wall targets");
  for (auto& w : walls_) compile_motion(w, w.spec.where);
}

WallStageBase::~WallStageBase() = default;

int WallStageBase::find(const std::string& name) const {
  for (int k = 0; k < wall_count(); ++k)
    if (walls_[k].spec.name == name) return k;
  return -1;
}

void WallStageBase::compile_motion(State& w, const std::string& where) {
  const WallMotion& m = w.spec.motion;
  w.force_expr = Expression();
  w.stress_expr = Expression();
  w.area_expr = Expression();
  w.has_target_prev = false;
  w.warned_overshoot = w.warned_unstable = false;
  refresh_reads_sample();
  if (m.mode != WallMode::servo) return;
  const ServoSpec& s = m.servo;
  const std::string key = where + ".servo";
  const bool has_force = !s.force.empty(), has_stress = !s.stress.empty();
  if (has_force == has_stress) throw InputError(key + ": give exactly one of force and stress");
  if (!s.area.empty() && !has_stress) throw InputError(key + ".area: only with stress");
  if (s.gain_auto) {
    if (!(s.alpha > 0 && s.alpha < 2))
      throw InputError(key + ".alpha: must be in (0, 2) (stability: K G dt = alpha), got " + fmt(s.alpha));
    if (!(s.max_speed > 0))
      throw InputError(key + ".max_speed: required with gain = \"auto\" (the speed of a wall that touches no grain)");
  } else if (!(s.gain > 0)) {
    throw InputError(key + ".gain: must be a positive number or \"auto\", got " + fmt(s.gain));
  }
  if (!(s.max_speed >= 0)) throw InputError(key + ".max_speed: must be >= 0, got " + fmt(s.max_speed));
  // Messages name the expression's own line in the scene when the reader recorded it.
  auto at = [&](const std::string& recorded, const char* k) { return recorded.empty() ? key + k : recorded; };
  if (has_force) w.force_expr = Expression(s.force, at(s.force_at, ".force"), vars_);
  if (has_stress) w.stress_expr = Expression(s.stress, at(s.stress_at, ".stress"), vars_);
  if (!s.area.empty()) w.area_expr = Expression(s.area, at(s.area_at, ".area"), vars_);
  refresh_reads_sample();
}

void WallStageBase::refresh_reads_sample() {
  const auto& names = sample_variable_names();
  reads_sample_ = false;
  for (const State& w : walls_)
    for (const Expression* e : {&w.force_expr, &w.stress_expr, &w.area_expr})
      if (!e->empty())
        for (const std::string& v : e->used_variables())
          if (std::find(names.begin(), names.end(), v) != names.end()) reads_sample_ = true;
}

void WallStageBase::set_motion(int k, const WallMotion& m, const std::string& where) {
  State& w = walls_.at(static_cast<std::size_t>(k));
  const WallMotion old = w.spec.motion;
  w.spec.motion = m;
  try {
    compile_motion(w, where);
  } catch (...) {
    w.spec.motion = old;
    compile_motion(w, w.spec.where);
    throw;
  }
  if (m.mode == WallMode::fixed) w.velocity = Vec3{0, 0, 0};
  if (m.mode == WallMode::translate) w.velocity = m.velocity;
  if (m.mode != WallMode::servo) w.target = 0;
  motion_ready_ = false;
}

void WallStageBase::set_position(int k, real position) {
  State& w = walls_.at(static_cast<std::size_t>(k));
  const int a = w.spec.axis;
  if (attached_ && (position < box_lo_[a] || position > box_hi_[a]))
    throw InputError(w.spec.where + ": new position " + fmt(position) + " lies outside domain.box along " +
                     axis_name(a));
  w.position = position;
  motion_ready_ = false;
  cand_valid_ = false;
}

void WallStageBase::start_phase(const Simulation& sim) {
  phase_time0_ = sim.time();
  phase_step0_ = sim.current_step();
  for (auto& w : walls_) w.has_target_prev = false;
}

void WallStageBase::attach(Simulation& sim) {
  if (attached_) return;
  const auto& ds = sim.domain().settings();
  box_lo_ = ds.lo;
  box_hi_ = ds.hi;
  const int H = history_size();
  for (auto& w : walls_) {
    w.hist_col = H > 0 ? sim.particles().add_aux("wall:" + w.spec.name, H) : 0;
    const int a = w.spec.axis;
    if (ds.periodic[a])
      throw InputError(w.spec.where + " '" + w.spec.name + "': axis = \"" + axis_name(a) +
                       "\", but domain.periodic makes that axis periodic: a wall normal to a periodic axis would "
                       "cut the periodic images (drop the wall or make the axis non-periodic)");
    // A wall outside the box would never meet a grain (and grains leaving the box are an error).
    if (w.position < box_lo_[a] || w.position > box_hi_[a])
      throw InputError(w.spec.where + ".position: " + fmt(w.position) + " lies outside domain.box along " +
                       axis_name(a) + " [" + fmt(box_lo_[a]) + ", " + fmt(box_hi_[a]) + "]");
  }
  volume0_ = volume();
  phase_time0_ = sim.time();
  phase_step0_ = sim.current_step();
  attached_ = true;
}

void WallStageBase::on_rebuild(Simulation& sim) {
  attach(sim);
  cand_valid_ = false;
  if (!sim.is_set_up()) check_overlap(sim, sim.run_settings().overlap_limit, true);
}

std::size_t WallStageBase::candidate_bytes() const {
  return (cand_.grain.span() + cand_.first_slot.span() + cand_.slot_wall.span() + cand_.mask.span()) * sizeof(int);
}

void WallStageBase::refresh_candidates(Simulation& sim, const WallGeom* geoms) {
  // Between neighbour rebuilds every grain stays within skin/2 of its position at the rebuild
  // (Simulation::needs_rebuild), so within skin of where it was when the list was built. A wall
  // moved by at most skin/4 since: a grain with r - R >= 1.5 skin then keeps r - R >= skin/4 > 0.
  const real skin = sim.skin();
  const int n_local = sim.particles().n_local;
  bool stale = !cand_valid_ || !sim.is_set_up() || n_local != cand_n_local_ || cand_position_.size() != walls_.size();
  for (int k = 0; k < wall_count() && !stale; ++k)
    if (!(std::abs(geoms[k].position - cand_position_[k]) <= 0.25 * skin)) stale = true;
  if (!stale) return;
  find_wall_candidates(sim.particles(), geoms, wall_count(), history_size(), 1.5 * skin, cand_);
  cand_valid_ = true;
  cand_n_local_ = n_local;
  cand_position_.resize(walls_.size());
  for (int k = 0; k < wall_count(); ++k) cand_position_[k] = geoms[k].position;
}

void WallStageBase::apply(Simulation& sim) {
  attach(sim);
  WallGeom geoms[max_walls];
  for (int k = 0; k < wall_count(); ++k) {
    const State& w = walls_[k];
    geoms[k].axis = w.spec.axis;
    geoms[k].sign = inward_sign(w.spec);
    geoms[k].position = w.position;
    geoms[k].velocity = w.velocity;
    geoms[k].hist_col = w.hist_col;
  }
  refresh_candidates(sim, geoms);
  std::vector<double> sums;
  compute_contacts(sim, geoms, sums);
  reduce_wall_sums_over_ranks(sim, sums);
  if (audit_) {
    const double* a = sums.data() + wall_count() * wall_sum_count;
    audit_elastic_ = a[0];
    audit_dashpot_ += a[1];
    audit_dashpot_now_ = a[1];
    audit_friction_ += a[2];
    // Work of the walls on the grains over this step (they moved at `velocity` in its drift).
    const double dt = sim.increment_dt();
    for (int k = 0; k < wall_count(); ++k) {
      const double* s = sums.data() + k * wall_sum_count;
      const Vec3 f_new{s[wall_fx], s[wall_fy], s[wall_fz]};
      work_walls_ += dt * 0.5 * dot(walls_[k].force + f_new, walls_[k].velocity);
    }
  }
  for (int k = 0; k < wall_count(); ++k) {
    State& w = walls_[k];
    const double* s = sums.data() + k * wall_sum_count;
    w.force = Vec3{s[wall_fx], s[wall_fy], s[wall_fz]};
    w.stiffness = s[wall_k];
    w.moment = s[wall_moment];
    w.contacts = static_cast<int>(std::lround(s[wall_contacts]));
  }
}

void WallStageBase::post_drift(Simulation& sim) {
  if (!motion_ready_) update_servo(sim);
  const real dt = sim.dt();
  for (auto& w : walls_) w.position += dt * w.velocity[w.spec.axis];
}

void WallStageBase::end_step(Simulation& sim) {
  // The grain-wall side of the overlap limit, on the steps the grain pairs are checked.
  const RunSettings& rs = sim.run_settings();
  if (rs.overlap_limit > 0 && rs.overlap_check_every > 0 && sim.current_step() % rs.overlap_check_every == 0)
    check_overlap(sim, rs.overlap_limit, false);
  update_servo(sim);
  // Other stages read the wall variables (membrane pressure expressions): always current.
  update_variables(sim);
}

real WallStageBase::normal_force(int k) const {
  const State& w = walls_[k];
  return inward_sign(w.spec) * w.force[w.spec.axis];
}

real WallStageBase::extent(int axis) const {
  int lo = -1, hi = -1;
  for (int k = 0; k < wall_count(); ++k) {
    if (walls_[k].spec.axis != axis) continue;
    if (walls_[k].spec.side == WallSide::lo && lo < 0) lo = k;
    if (walls_[k].spec.side == WallSide::hi && hi < 0) hi = k;
  }
  if (lo >= 0 && hi >= 0) return walls_[hi].position - walls_[lo].position;
  const real l = box_hi_[axis] - box_lo_[axis];
  return l;
}

real WallStageBase::face_area(int k) const {
  const int a = walls_[k].spec.axis;
  const auto length = [&](int d) { return membrane_extent_[d] > 0 ? membrane_extent_[d] : extent(d); };
  return length((a + 1) % 3) * length((a + 2) % 3);
}

real WallStageBase::volume() const { return extent(0) * extent(1) * extent(2); }

real WallStageBase::volumetric_strain() const { return volume0_ > 0 ? (volume0_ - volume()) / volume0_ : 0.0; }

real WallStageBase::mean_stress() const {
  real sum = 0;
  int axes = 0;
  for (int a = 0; a < 3; ++a) {
    real s = 0;
    int n = 0;
    for (int k = 0; k < wall_count(); ++k)
      if (walls_[k].spec.axis == a) {
        s += stress(k);
        ++n;
      }
    if (n > 0) {
      sum += s / n;
      ++axes;
    }
  }
  return axes > 0 ? sum / axes : 0.0;
}

void WallStageBase::update_variables(const Simulation& sim) {
  // Order as in the constructor: time, step, dt, phase_time, phase_step, mean_wall_stress,
  // volumetric_strain; per wall the order of per_wall_fields.
  const double globals[] = {sim.time(),
                            static_cast<double>(sim.current_step()),
                            sim.dt(),
                            sim.time() - phase_time0_,
                            static_cast<double>(sim.current_step() - phase_step0_),
                            mean_stress(),
                            volumetric_strain()};
  for (std::size_t g = 0; g < global_vars_.size(); ++g) *global_vars_[g] = globals[g];
  if (reads_sample_ && sample_fill_) sample_fill_(sim, vars_);
  for (int k = 0; k < wall_count(); ++k) {
    const State& w = walls_[k];
    const real vel = w.velocity[w.spec.axis];
    const double values[] = {w.position, w.position, vel,       vel,          normal_force(k), w.force.x,
                             w.force.y,  w.force.z,  stress(k), face_area(k), w.stiffness,     double(w.contacts)};
    static_assert(sizeof(values) / sizeof(values[0]) == sizeof(per_wall_fields) / sizeof(per_wall_fields[0]),
                  "one value per per_wall_fields entry");
    for (std::size_t f = 0; f < wall_vars_[k].size(); ++f) *wall_vars_[k][f] = values[f];
  }
}

void WallStageBase::warn(const std::string& msg) {
  warnings_.push_back(msg);
  std::cerr << "kdem: warning: " << msg << "\n";
}

real WallStageBase::servo_target(int k) {
  State& w = walls_[k];
  if (!w.force_expr.empty()) return w.force_expr.eval();
  const real area = w.area_expr.empty() ? face_area(k) : w.area_expr.eval();
  return w.stress_expr.eval() * area;
}

void WallStageBase::update_servo(const Simulation& sim) {
  motion_ready_ = true;
  bool any = false;
  for (const auto& w : walls_) any = any || w.spec.motion.mode == WallMode::servo;
  if (!any) return;
  update_variables(sim);
  const real dt = sim.dt();
  for (int k = 0; k < wall_count(); ++k) {
    State& w = walls_[k];
    if (w.spec.motion.mode != WallMode::servo) continue;
    const ServoSpec& s = w.spec.motion.servo;
    const real ft = servo_target(k);
    if (!std::isfinite(ft)) {
      std::ostringstream o;
      o << "step " << sim.current_step() << ": wall " << w.spec.name << ": servo target force is " << ft << " ("
        << (w.force_expr.empty() ? w.stress_expr.text() : w.force_expr.text()) << ")";
      throw NumericalError(o.str());
    }
    const real err = ft - normal_force(k);
    const real K = w.stiffness;
    real u;  // along the inward normal: > 0 moves the wall into the sample
    if (s.gain_auto) {
      if (K > 0)
        u = s.alpha / (K * dt) * err;
      else
        u = err > 0 ? s.max_speed : (err < 0 ? -s.max_speed : real(0));
    } else {
      u = s.gain * err;
      const real kgdt = K * s.gain * dt;
      if (kgdt >= 2 && !w.warned_unstable) {
        w.warned_unstable = w.warned_overshoot = true;
        warn("wall " + w.spec.name + ": servo gain " + fmt(s.gain) + " gives K G dt = " + fmt(kgdt) +
             " >= 2 (K = " + fmt(K) +
             " N/m): the force control is UNSTABLE (need K G dt < 2, < 1 to avoid "
             "overshoot); use gain = \"auto\" or a gain below " +
             fmt(1.0 / (K * dt)));
      } else if (kgdt >= 1 && !w.warned_overshoot) {
        w.warned_overshoot = true;
        warn("wall " + w.spec.name + ": servo gain " + fmt(s.gain) + " gives K G dt = " + fmt(kgdt) +
             " >= 1 (K = " + fmt(K) + " N/m): the wall force will overshoot and oscillate (K G dt < 1 avoids it)");
      }
    }
    if (s.feed_forward && w.has_target_prev && K > 0) u += (ft - w.target_prev) / (dt * K);
    w.target_prev = ft;
    w.has_target_prev = true;
    if (s.max_speed > 0) u = std::clamp(u, -s.max_speed, s.max_speed);
    w.target = ft;
    Vec3 vel{0, 0, 0};
    const real sign = inward_sign(w.spec);
    if (w.spec.axis == 0) vel.x = sign * u;
    if (w.spec.axis == 1) vel.y = sign * u;
    if (w.spec.axis == 2) vel.z = sign * u;
    w.velocity = vel;
  }
}

std::vector<std::string> WallStageBase::thermo_columns() const {
  std::vector<std::string> cols;
  for (const auto& w : walls_) {
    const std::string& n = w.spec.name;
    for (const char* f : {"position", "velocity", "force", "force_x", "force_y", "force_z", "stress", "target",
                          "stiffness", "contacts"})
      cols.push_back(n + "_" + f);
  }
  if (!walls_.empty()) {
    cols.push_back("mean_wall_stress");
    cols.push_back("volumetric_strain");
  }
  if (audit_)
    for (const char* c :
         {"energy_elastic_wall", "energy_dissipated_wall_dashpot", "energy_dissipated_wall_friction", "work_walls"})
      cols.push_back(c);
  return cols;
}

void WallStageBase::thermo_values(Simulation& sim, ThermoValues& row) {
  attach(sim);
  if (!motion_ready_) {
    // The servo has not run since the last change (the row at step 0, or after a phase set a
    // new motion): show the target it will aim at from this state rather than 0 or a stale one
    // (the servo itself still runs in the next drift; nothing else changes).
    update_variables(sim);
    for (int k = 0; k < wall_count(); ++k)
      if (walls_[k].spec.motion.mode == WallMode::servo) {
        const real ft = servo_target(k);
        if (std::isfinite(ft)) walls_[k].target = ft;
      }
  }
  for (int k = 0; k < wall_count(); ++k) {
    const State& w = walls_[k];
    const std::string& n = w.spec.name;
    row.emplace_back(n + "_position", w.position);
    row.emplace_back(n + "_velocity", w.velocity[w.spec.axis]);
    row.emplace_back(n + "_force", normal_force(k));
    row.emplace_back(n + "_force_x", w.force.x);
    row.emplace_back(n + "_force_y", w.force.y);
    row.emplace_back(n + "_force_z", w.force.z);
    row.emplace_back(n + "_stress", stress(k));
    row.emplace_back(n + "_target", w.spec.motion.mode == WallMode::servo ? w.target : 0.0);
    row.emplace_back(n + "_stiffness", w.stiffness);
    row.emplace_back(n + "_contacts", static_cast<double>(w.contacts));
  }
  if (!walls_.empty()) {
    row.emplace_back("mean_wall_stress", mean_stress());
    row.emplace_back("volumetric_strain", volumetric_strain());
  }
  if (audit_) {
    row.emplace_back("energy_elastic_wall", audit_elastic_);
    row.emplace_back("energy_dissipated_wall_dashpot", reported_dissipation(audit_dashpot_, audit_dashpot_now_));
    row.emplace_back("energy_dissipated_wall_friction", audit_friction_);
    row.emplace_back("work_walls", work_walls_);
  }
}

void WallStageBase::save_state(StateWriter& out) const {
  std::vector<double> d;
  std::vector<std::int64_t> n;
  for (const auto& w : walls_) {
    for (double v : {w.position, w.velocity.x, w.velocity.y, w.velocity.z, w.force.x, w.force.y, w.force.z, w.stiffness,
                     w.target, w.target_prev})
      d.push_back(v);
    for (std::int64_t v : {std::int64_t(w.contacts), std::int64_t(w.has_target_prev), std::int64_t(w.warned_overshoot),
                           std::int64_t(w.warned_unstable), std::int64_t(w.spec.motion.mode)})
      n.push_back(v);
  }
  out.write("walls_real", d);
  out.write("walls_int", n);
  out.attribute("wall_count", static_cast<std::int64_t>(walls_.size()));
  out.attribute("volume0", volume0_);
  out.attribute("phase_time0", phase_time0_);
  out.attribute("phase_step0", static_cast<std::int64_t>(phase_step0_));
  out.attribute("motion_ready", static_cast<std::int64_t>(motion_ready_));
  if (audit_) out.write("energy_audit", std::vector<double>{audit_dashpot_, audit_friction_, work_walls_});
  out.write("membrane_extent", std::vector<double>(membrane_extent_.begin(), membrane_extent_.end()));
  std::vector<double> moments;
  for (const auto& w : walls_) moments.push_back(w.moment);
  out.write("wall_moment", moments);
}

void WallStageBase::load_state(StateReader& in) {
  if (in.attribute_int("wall_count") != static_cast<std::int64_t>(walls_.size()))
    throw InputError("checkpoint: it holds " + std::to_string(in.attribute_int("wall_count")) +
                     " walls, the scene defines " + std::to_string(walls_.size()));
  const auto d = in.read_doubles("walls_real");
  const auto n = in.read_ints("walls_int");
  if (d.size() != 10 * walls_.size() || n.size() != 5 * walls_.size())
    throw InputError("checkpoint: wall state has the wrong size (incompatible kdem version)");
  for (std::size_t k = 0; k < walls_.size(); ++k) {
    State& w = walls_[k];
    const double* a = d.data() + 10 * k;
    const std::int64_t* b = n.data() + 5 * k;
    if (b[4] != static_cast<std::int64_t>(w.spec.motion.mode))
      throw InputError("checkpoint: wall " + w.spec.name +
                       " was in another motion mode when the checkpoint was written (restore the phases first)");
    w.position = a[0];
    w.velocity = Vec3{a[1], a[2], a[3]};
    w.force = Vec3{a[4], a[5], a[6]};
    w.stiffness = a[7];
    w.target = a[8];
    w.target_prev = a[9];
    w.contacts = static_cast<int>(b[0]);
    w.has_target_prev = b[1] != 0;
    w.warned_overshoot = b[2] != 0;
    w.warned_unstable = b[3] != 0;
  }
  volume0_ = in.attribute_double("volume0");
  phase_time0_ = in.attribute_double("phase_time0");
  phase_step0_ = static_cast<long>(in.attribute_int("phase_step0"));
  motion_ready_ = in.attribute_int("motion_ready") != 0;
  if (audit_ && in.has("energy_audit")) {
    const auto e = in.read_doubles("energy_audit");
    if (e.size() == 3) {
      audit_dashpot_ = e[0];
      audit_friction_ = e[1];
      work_walls_ = e[2];
    }
  }
  if (in.has("membrane_extent")) {  // (absent in checkpoints written before the membrane extent)
    const auto e = in.read_doubles("membrane_extent");
    for (std::size_t d = 0; d < 3 && d < e.size(); ++d) membrane_extent_[d] = e[d];
  }
  if (in.has("wall_moment")) {
    const auto m = in.read_doubles("wall_moment");
    for (std::size_t k = 0; k < walls_.size() && k < m.size(); ++k) walls_[k].moment = m[k];
  }
}

}  // namespace kdem
