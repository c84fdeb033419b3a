#include "core/simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "core/error.hpp"
#include "core/grain_buffer.hpp"
#include "core/integrator.hpp"
#include "core/math.hpp"

namespace kdem {

Simulation::Simulation(const DomainSettings& domain, const RunSettings& run, Comm comm)
    : domain_(domain, comm), run_(run) {}

Simulation::~Simulation() = default;

namespace {
double seconds_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

Simulation::StepTimes Simulation::step_times() const {
  StepTimes t;
  t.comm = domain_.comm_stats().seconds + (Comm::collective_seconds() - collective_base_);
  t.neighbor = neighbor_seconds_;
  for (std::size_t k = 0; k < stages_.size(); ++k)
    t.stages.emplace_back(stages_[k]->name(), k < stage_seconds_.size() ? stage_seconds_[k] : 0.0);
  return t;
}

void Simulation::reset_step_times() {
  domain_.reset_comm_stats();
  collective_base_ = Comm::collective_seconds();
  neighbor_seconds_ = 0;
  stage_seconds_.assign(stages_.size(), 0.0);
}

void Simulation::add_stage(std::unique_ptr<Stage> s) {
  stages_.push_back(std::move(s));
  set_up_ = false;
}

void Simulation::add_group(GroupMotion g, const std::vector<tag_t>& tags) {
  if (groups_.size() >= 32) throw InputError("[[group]]: at most 32 groups are supported");
  g.bit = static_cast<int>(groups_.size());
  const std::uint32_t bit = 1u << g.bit;
  // Tags are matched on the host once; groups are set up before the run.
  auto htag = Kokkos::create_mirror_view_and_copy(HostSpace(), particles_.tag);
  auto hmask = Kokkos::create_mirror_view_and_copy(HostSpace(), particles_.group_mask);
  std::vector<tag_t> sorted(tags);
  std::sort(sorted.begin(), sorted.end());
  std::vector<bool> found(sorted.size(), false);
  for (int i = 0; i < particles_.n_local; ++i) {
    auto it = std::lower_bound(sorted.begin(), sorted.end(), htag(i));
    if (it != sorted.end() && *it == htag(i)) {
      hmask(i) |= bit;
      found[static_cast<std::size_t>(it - sorted.begin())] = true;
    }
  }
  // Grains may live on other ranks: an id is missing only if no rank has it.
  std::vector<double> found_anywhere(found.begin(), found.end());
  comm().sum_in_place(found_anywhere);
  for (std::size_t k = 0; k < sorted.size(); ++k)
    if (found_anywhere[k] == 0) {
      std::ostringstream msg;
      msg << "[[group]] '" << g.name << "' ids: no grain has id " << sorted[k];
      throw InputError(msg.str());
    }
  Kokkos::deep_copy(particles_.group_mask, hmask);
  groups_.push_back(std::move(g));
  update_prescribed_motion();
}

int Simulation::group_index(const std::string& name) const {
  for (std::size_t k = 0; k < groups_.size(); ++k)
    if (groups_[k].name == name) return static_cast<int>(k);
  return -1;
}

void Simulation::set_group_motion(std::size_t k, const GroupMotion& m) {
  GroupMotion& g = groups_.at(k);
  const std::string name = g.name;
  const int bit = g.bit;
  g = m;
  g.name = name;
  g.bit = bit;
  update_prescribed_motion();
}

void Simulation::set_group_driver(std::unique_ptr<GroupDriver> d) {
  group_driver_ = std::move(d);
  update_prescribed_motion();
}

void Simulation::update_prescribed_motion() {
  // A driver may prescribe a velocity from any step on: the kick, the motion and the drift
  // are then separate passes whatever the groups hold now.
  prescribed_motion_ = group_driver_ != nullptr;
  for (const GroupMotion& g : groups_)
    prescribed_motion_ = prescribed_motion_ || g.set_velocity || g.set_angular_velocity;
}

real Simulation::interaction_width() const {
  real extra = 0;
  for (auto& s : stages_) extra = std::max(extra, static_cast<real>(s->interaction_reach()));
  return 2 * max_radius_ + skin_ + extra;
}

void Simulation::setup(bool compute_initial_forces) {
  // Every rank was given all grains; from here on each keeps those of its sub-domain.
  domain_.keep_owned(particles_);
  const auto radius = particles_.radius;
  const int n = particles_.n_local;
  real rmax = 0, rsum = 0;
  Kokkos::parallel_reduce(
      "kdem::core::max_radius", Kokkos::RangePolicy<ExecSpace>(0, n),
      KOKKOS_LAMBDA(const int i, real& m) {
        if (radius(i) > m) m = radius(i);
      },
      Kokkos::Max<real>(rmax));
  Kokkos::parallel_reduce(
      "kdem::core::sum_radius", Kokkos::RangePolicy<ExecSpace>(0, n),
      KOKKOS_LAMBDA(const int i, real& s) { s += radius(i); }, rsum);
  // Ghost width and skin must be the same on every rank.
  max_radius_ = comm().max(rmax);
  rsum = comm().sum(rsum);
  const std::int64_t n_all = grain_count();
  // Default skin: 10 % of the mean diameter (LAMMPS granular inputs typically use 0.1-0.5 d).
  skin_ = run_.skin > 0 ? run_.skin : (n_all > 0 ? 0.2 * rsum / static_cast<double>(n_all) : 0.0);
  domain_.check_width(interaction_width());
  // Driven groups take their velocities at the current time before the initial forces (a
  // restart keeps the checkpoint's).
  if (compute_initial_forces && group_driver_) apply_group_motion(time_ - 0.5 * run_.dt, time_ + 0.5 * run_.dt);
  rebuild();
  if (compute_initial_forces) {
    in_setup_forces_ = true;
    compute_forces();
    in_setup_forces_ = false;
  }
  set_up_ = true;
}

void Simulation::rebuild_now() {
  if (!set_up_) {
    setup();
    return;
  }
  rebuild();
}

void Simulation::rebuild() {
  // Timed as "neighbor" less what the exchanges and collectives inside took (step_times()).
  const double t0 = seconds_now(), d0 = domain_.comm_stats().seconds, c0 = Comm::collective_seconds();
  std::vector<PairState*> states;
  for (auto& s : stages_)
    for (PairState* ps : s->pair_states()) states.push_back(ps);
  domain_.migrate(particles_, states, step_);
  const real width = interaction_width();
  if (run_.sort_every > 0 && rebuilds_ % run_.sort_every == 0) sort_owned_by_cell(particles_, width);
  domain_.build_ghosts(particles_, width);
  real extra = 0;
  for (auto& s : stages_) extra = std::max(extra, static_cast<real>(s->interaction_reach()));
  neighbors_.build(particles_, domain_, skin_ + extra, width);
  Kokkos::deep_copy(Kokkos::subview(particles_.x_at_build, std::make_pair(0, particles_.n_local), Kokkos::ALL),
                    Kokkos::subview(particles_.x, std::make_pair(0, particles_.n_local), Kokkos::ALL));
  for (auto& s : stages_) s->on_rebuild(*this);
  ++rebuilds_;
  rebuild_requested_ = false;
  growth_since_build_ = 0;
  neighbor_seconds_ += (seconds_now() - t0) - (domain_.comm_stats().seconds - d0) - (Comm::collective_seconds() - c0);
}

void Simulation::check_finite(const VecView& field, const char* what, const std::string& where) const {
  // Every rank must stop together, with the same message.
  const std::int64_t first = comm().min(static_cast<std::int64_t>(integrator::first_nonfinite(particles_, field)));
  if (first == std::numeric_limits<std::int64_t>::max()) return;
  std::ostringstream msg;
  msg << "step " << step_ << ": non-finite " << what << " on grain tag " << first << " after " << where
      << " (a time step above the stable limit, an extreme overlap or a zero-mass grain can cause this)";
  throw NumericalError(msg.str());
}

OverlapExtremes Simulation::overlap_extremes() const {
  if (in_thermo_row_ && overlap_row_ == thermo_rows_) return overlap_kept_;
  const auto x = particles_.x;
  const auto radius = particles_.radius;
  const auto offs = neighbors_.offsets, nbrs = neighbors_.neighbors;
  const int n_local = particles_.n_local;
  // Every rank takes the same collective path (an empty rank reduces the identity). One pass
  // for both maxima: MinMax's min_val holds -(largest overlap), its max_val the largest ratio.
  Kokkos::MinMaxScalar<real> mm;
  mm.min_val = Kokkos::reduction_identity<real>::min();
  mm.max_val = Kokkos::reduction_identity<real>::max();
  if (set_up_ && n_local > 0 && static_cast<int>(offs.extent(0)) >= n_local + 1)
    Kokkos::parallel_reduce(
        "kdem::core::overlap_ratio", Kokkos::RangePolicy<ExecSpace>(0, n_local),
        KOKKOS_LAMBDA(const int i, Kokkos::MinMaxScalar<real>& m) {
          for (int k = offs(i); k < offs(i + 1); ++k) {
            const int j = nbrs(k);
            real d2 = 0;
            for (int a = 0; a < 3; ++a) d2 += (x(i, a) - x(j, a)) * (x(i, a) - x(j, a));
            // Only a pair that may overlap can raise a maximum above 0 (the margin keeps the pairs
            // whose rounded overlap is +-0 at exact touch; a non-finite d2 is skipped: the
            // non-finite check names such a grain).
            const real rsum = radius(i) + radius(j);
            if (!(d2 <= rsum * rsum * real(1 + 1e-12))) continue;
            const real ov = rsum - math::sqrt(d2);
            const real ratio = ov / math::min(radius(i), radius(j));
            if (-ov < m.min_val) m.min_val = -ov;
            if (ratio > m.max_val) m.max_val = ratio;
          }
        },
        Kokkos::MinMax<real>(mm));
  OverlapExtremes e;
  e.max_overlap = comm().max(std::max(-static_cast<double>(mm.min_val), 0.0));
  e.max_overlap_ratio = comm().max(std::max(static_cast<double>(mm.max_val), 0.0));
  if (in_thermo_row_) {
    overlap_row_ = thermo_rows_;
    overlap_kept_ = e;
  }
  return e;
}

void Simulation::keep_row_overlap_extremes(const OverlapExtremes& e) const {
  if (!in_thermo_row_) return;
  overlap_row_ = thermo_rows_;
  overlap_kept_ = e;
}

void Simulation::check_overlap() const {
  const real limit = run_.overlap_limit;
  if (!(limit > 0) || !set_up_) return;
  const double global = overlap_extremes().max_overlap_ratio;
  if (!(global > limit)) return;
  // Exceeded (the run stops): find the pair on the host; the rank holding it names the tags.
  const int n_local = particles_.n_local;
  const bool have = n_local > 0 && static_cast<int>(neighbors_.offsets.extent(0)) >= n_local + 1;
  auto hx = Kokkos::create_mirror_view_and_copy(HostSpace(), particles_.x);
  auto hr = Kokkos::create_mirror_view_and_copy(HostSpace(), particles_.radius);
  auto ho = Kokkos::create_mirror_view_and_copy(HostSpace(), neighbors_.offsets);
  auto hn = Kokkos::create_mirror_view_and_copy(HostSpace(), neighbors_.neighbors);
  auto ht = Kokkos::create_mirror_view_and_copy(HostSpace(), particles_.tag);
  std::int64_t ti = -1, tj = -1;
  double best = -1;
  for (int i = 0; have && i < n_local; ++i)
    for (int k = ho(i); k < ho(i + 1); ++k) {
      const int j = hn(k);
      real d2 = 0;
      for (int a = 0; a < 3; ++a) d2 += (hx(i, a) - hx(j, a)) * (hx(i, a) - hx(j, a));
      const double ratio = (hr(i) + hr(j) - std::sqrt(d2)) / std::min(hr(i), hr(j));
      if (ratio > best) {
        best = ratio;
        ti = static_cast<std::int64_t>(std::min(ht(i), ht(j)));
        tj = static_cast<std::int64_t>(std::max(ht(i), ht(j)));
      }
    }
  const bool mine = best >= global - 1e-12 * std::abs(global);
  ti = comm().max(mine ? ti : std::int64_t(-1));
  tj = comm().max(mine ? tj : std::int64_t(-1));
  std::ostringstream msg;
  msg.precision(6);
  msg << "step " << step_ << ": grains tag " << ti << " and tag " << tj << " overlap by " << global
      << " x the smaller radius, above the overlap limit " << limit
      << " (run.overlap_limit; too large a time step, too soft a contact or too fast an impact; 0 = off)";
  throw NumericalError(msg.str());
}

void Simulation::compute_forces(bool checked) {
  if (!forces_reset_) integrator::zero_forces(particles_, domain_.settings().gravity);
  forces_reset_ = false;
  if (stage_seconds_.size() != stages_.size()) stage_seconds_.resize(stages_.size(), 0.0);
  for (std::size_t k = 0; k < stages_.size(); ++k) {
    Stage* s = stages_[k].get();
    const double t0 = seconds_now(), c0 = Comm::collective_seconds();
    s->apply(*this);
    stage_seconds_[k] += (seconds_now() - t0) - (Comm::collective_seconds() - c0);
    if (checked) {
      check_finite(particles_.f, "force", "stage '" + s->name() + "'");
      check_finite(particles_.torque, "torque", "stage '" + s->name() + "'");
    }
  }
}

int Simulation::half_kick(bool check) {
  const int bad = integrator::half_kick(particles_, run_.dt, check);
  // Every rank must take the same branch (the diagnosis after a bad kick is collective).
  return check ? comm().sum(bad) : 0;
}

void Simulation::apply_group_motion(double t0, double t1) {
  if (!prescribed_motion_) return;
  if (group_driver_) group_driver_->update(*this, t0, t1);
  for (const auto& g : groups_) integrator::apply_group_motion(particles_, g);
}

void Simulation::drift() {
  // Every rank must agree on whether to rebuild (the rebuild is collective).
  max_displacement2_ = comm().max(integrator::drift(particles_, run_.dt));
}

bool Simulation::needs_rebuild() const {
  // Half the skin: two grains approaching each other each move at most skin/2.
  // (Under MPI this maximum is reduced over ranks: every rank must rebuild together.)
  // Radius growth since the build (grow_radii) takes its share of the half skin first
  // (without growth the test is the plain displacement one).
  const real half = 0.5 * skin_ - growth_since_build_;
  return rebuild_requested_ || (growth_since_build_ > 0 && !(half > 0)) || max_displacement2_ > half * half;
}

void Simulation::grow_radii(real factor) {
  if (!set_up_) setup();
  const real f3 = factor * factor * factor, f5 = f3 * factor * factor;
  const auto radius = particles_.radius, mass = particles_.mass, inertia = particles_.inertia;
  Kokkos::parallel_for(
      "kdem::core::grow_radii", Kokkos::RangePolicy<ExecSpace>(0, particles_.n_total()), KOKKOS_LAMBDA(const int i) {
        radius(i) *= factor;
        mass(i) *= f3;
        inertia(i) *= f5;
      });
  // Rounding is monotonic: the largest of the scaled radii is the scaled largest radius, bit
  // for bit (a restart's setup, which reduces the radii, finds the same value).
  const real grown = max_radius_ * factor;
  growth_since_build_ += grown - max_radius_;
  max_radius_ = grown;
  domain_.check_width(interaction_width());
}

void Simulation::step() {
  if (!set_up_) setup();
  if (!prescribed_motion_) {
    // No prescribed motion between the kick and the drift: one pass over the grains, which
    // also resets the forces for this step's compute_forces (nothing reads f or torque between
    // the two: post_drift stages, migration, sort and ghosts carry them along unused).
    max_displacement2_ = comm().max(integrator::kick_drift(particles_, run_.dt, &domain_.settings().gravity));
    forces_reset_ = true;
  } else {
    half_kick();
    apply_group_motion(time_, time_ + run_.dt);
    drift();
  }
  for (auto& s : stages_) s->post_drift(*this);
  if (needs_rebuild())
    rebuild();
  else
    domain_.update_ghosts(particles_);
  compute_forces();
  const bool checked = run_.check_every > 0 && (step_ + 1) % run_.check_every == 0;
  if (half_kick(checked) > 0) {
    // Something became non-finite in this step's forces or kick: find out where. Forces are
    // recomputed stage by stage with a check after each (the run stops, so re-applying a
    // stage's history update does no harm); if they are all finite, the kick itself was.
    compute_forces(true);
    check_finite(particles_.v, "velocity", "the half kick (integrator: check masses and inertias)");
    check_finite(particles_.w, "angular velocity", "the half kick (integrator: check masses and inertias)");
  }
  apply_group_motion(time_ + 0.5 * run_.dt, time_ + 1.5 * run_.dt);
  ++step_;
  time_ += run_.dt;
  if (run_.overlap_limit > 0 && run_.overlap_check_every > 0 && step_ % run_.overlap_check_every == 0) check_overlap();
  for (auto& s : stages_) s->end_step(*this);
}

void Simulation::run(long n) {
  for (long k = 0; k < n; ++k) step();
}

double Simulation::kinetic_energy() const {
  const auto v = particles_.v, w = particles_.w;
  const auto mass = particles_.mass, inertia = particles_.inertia;
  double ke = 0;
  Kokkos::parallel_reduce(
      "kdem::core::kinetic_energy", Kokkos::RangePolicy<ExecSpace>(0, particles_.n_local),
      KOKKOS_LAMBDA(const int i, double& e) {
        real v2 = 0, w2 = 0;
        for (int d = 0; d < 3; ++d) {
          v2 += v(i, d) * v(i, d);
          w2 += w(i, d) * w(i, d);
        }
        e += 0.5 * (mass(i) * v2 + inertia(i) * w2);
      },
      ke);
  return comm().sum(ke);  // thermo figures are totals over ranks
}

std::int64_t Simulation::grain_count() const { return comm().sum(static_cast<std::int64_t>(particles_.n_local)); }

std::vector<std::string> Simulation::thermo_columns() const {
  std::vector<std::string> cols = {"step", "time", "kinetic_energy"};
  for (auto& s : stages_)
    for (auto& c : s->thermo_columns()) cols.push_back(c);
  for (auto& m : measures_)
    for (auto& c : m->thermo_columns()) cols.push_back(c);
  if (derived_)
    for (auto& c : derived_->thermo_columns()) cols.push_back(c);
  return cols;
}

bool Simulation::wants_contact_network() const {
  for (auto& s : stages_)
    if (s->uses_contact_network()) return true;
  for (auto& m : measures_)
    if (m->uses_contact_network()) return true;
  return derived_ && derived_->uses_contact_network();
}

ThermoValues Simulation::thermo_values() {
  if (!set_up_) setup();
  // The row scope (thermo_row()), closed also when a measurement throws.
  struct RowScope {
    bool& open;
    explicit RowScope(bool& o) : open(o) { open = true; }
    ~RowScope() { open = false; }
  };
  ++thermo_rows_;
  const RowScope scope(in_thermo_row_);
  ThermoValues row;
  row.emplace_back("step", static_cast<double>(step_));
  row.emplace_back("time", time_);
  row.emplace_back("kinetic_energy", kinetic_energy());
  // Ghosts carry the velocities of the last ghost update (before this step's second half
  // kick); stages that measure at thermo rows from pairs with a ghost partner (contact moment,
  // energies) need their owners' end-of-step values, as one rank has them. Positions are
  // unchanged by this, so the trajectory is not affected. Collective (thermo rows are); with
  // one rank it refreshes the periodic images.
  domain_.update_ghosts(particles_);
  for (auto& s : stages_) s->begin_thermo_row(*this);
  check_overlap();
  for (auto& s : stages_) s->thermo_values(*this, row);
  for (auto& m : measures_) m->thermo_values(*this, row);
  if (derived_) derived_->thermo_values(*this, row);
  return row;
}

std::size_t Simulation::memory_bytes() const {
  std::size_t b = particles_.memory_bytes() + neighbors_.memory_bytes();
  for (auto& s : stages_) b += s->memory_bytes();
  for (auto& m : measures_) b += m->memory_bytes();
  if (derived_) b += derived_->memory_bytes();
  return b;
}

}  // namespace kdem
