#include "boundary/membrane_stage.hpp"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <limits>

#include "boundary/grain_gather.hpp"
#include "boundary/laguerre_cell.hpp"
#include "boundary/sample_variables.hpp"
#include "boundary/scene_variables.hpp"
#include "boundary/wall_stage.hpp"
#include "core/error.hpp"
#include "core/grain_extent.hpp"
#include "core/math.hpp"

namespace kdem {

namespace {

template <class V>
void ensure(V& view, std::size_t n) {
  if (view.extent(0) < n) view = V(Kokkos::view_alloc(Kokkos::WithoutInitializing, view.label()), n + n / 8 + 16);
}

const char* side_names[6] = {"xlo", "xhi", "ylo", "yhi", "zlo", "zhi"};
const char* axis_names[3] = {"x", "y", "z"};

// Face sums of the second tessellation: per side, sum of a n_f (3 components), then faces, the
// volume the membrane cuts off the boundary cells (first minus second cell volume), and per
// pressure axis d and component c the sum of a t n_c^2 (t the distance of the face's radical
// plane from the grain centre: the membrane's average-stress moment per unit pressure).
enum : int { sums_faces = 18, sums_cut = 19, sums_moment = 20, sums_count = 29 };

struct FaceForceKernel {
  using value_type = double[];
  unsigned value_count;
  IntView cells, first_cell, face_offset, face_count, face_neighbor, imag_side;
  RealView face_area, volume_first, volume_second, point_r;
  VecView point_x;
  VecView face_normal;
  Kokkos::View<real**, Kokkos::LayoutRight, MemSpace> aux;
  int col, n_real;
  IntView skip;     // non-empty: cells k with skip(k) != 0 are left out (recomputed elsewhere)
  IntView aux_row;  // non-empty: the grain row of cell k (else its point cells(k))

  // The face sums of the second cells `second` (cells(k): their points in px/pr).
  FaceForceKernel(const IntView& cells_, const IntView& first_cell_, const RealView& volume_first_,
                  const Tessellation& second, const VecView& px, const RealView& pr, const IntView& imag_side_,
                  const Kokkos::View<real**, Kokkos::LayoutRight, MemSpace>& aux_, int col_, int n_real_)
      : value_count(sums_count),
        cells(cells_),
        first_cell(first_cell_),
        face_offset(second.face_offset),
        face_count(second.face_count),
        face_neighbor(second.face_neighbor),
        imag_side(imag_side_),
        face_area(second.face_area),
        volume_first(volume_first_),
        volume_second(second.volume),
        point_r(pr),
        point_x(px),
        face_normal(second.face_normal),
        aux(aux_),
        col(col_),
        n_real(n_real_) {}

  std::vector<double> sum(int n, const char* label) const {
    Kokkos::View<double*, HostSpace> result("kdem::membrane::sums", sums_count);
    Kokkos::parallel_reduce(label, Kokkos::RangePolicy<ExecSpace>(0, n), *this, result);
    Kokkos::fence();
    return std::vector<double>(result.data(), result.data() + sums_count);
  }

  KOKKOS_INLINE_FUNCTION void operator()(const int k, value_type sums) const {
    if (skip.extent(0) > 0 && skip(k) != 0) return;
    const int i = cells(k);
    const int row = aux_row.extent(0) > 0 ? aux_row(k) : i;
    real s[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
    const int b = face_offset(k), e = b + face_count(k);
    for (int q = b; q < e; ++q) {
      const int side = imag_side(face_neighbor(q) - n_real);
      const int d = side / 2;
      const real a = face_area(q);
      for (int c = 0; c < 3; ++c) {
        const real v = a * face_normal(q, c);
        s[3 * d + c] += v;
        sums[3 * side + c] += v;
      }
      sums[sums_faces] += 1.0;
      // Radical plane of i and the imaginary grain m: at t = (D^2 + R_i^2 - R_m^2) / (2 D) from x_i.
      const int m = face_neighbor(q);
      real D2 = 0;
      for (int c = 0; c < 3; ++c) D2 += (point_x(m, c) - point_x(i, c)) * (point_x(m, c) - point_x(i, c));
      const real D = math::sqrt(D2);
      const real t = (D2 + point_r(i) * point_r(i) - point_r(m) * point_r(m)) / (2 * D);
      for (int c = 0; c < 3; ++c) sums[sums_moment + 3 * d + c] += a * t * face_normal(q, c) * face_normal(q, c);
    }
    sums[sums_cut] += volume_first(first_cell(k)) - volume_second(k);
    for (int c = 0; c < 9; ++c) aux(row, col + c) = s[c];
  }
};

// Bit mask of the container sides grain i may be a boundary grain of (a functor, not a lambda,
// so that kernels can capture it on every backend).
struct AllowedSides {
  VecView x;
  real clo[3], chi[3], reach[3];
  int act[3];
  KOKKOS_INLINE_FUNCTION int operator()(const int i) const {
    int mask = 0;
    for (int d = 0; d < 3; ++d) {
      if (!act[d]) continue;
      if (x(i, d) - clo[d] <= reach[d]) mask |= 1 << (2 * d);
      if (chi[d] - x(i, d) <= reach[d]) mask |= 1 << (2 * d + 1);
    }
    return mask;
  }
};

template <class T>
Kokkos::View<T*, MemSpace> to_device(const std::vector<T>& v, const char* label) {
  Kokkos::View<T*, MemSpace> d(Kokkos::view_alloc(Kokkos::WithoutInitializing, std::string(label)),
                               std::max<std::size_t>(v.size(), 1));
  const Kokkos::View<const T*, HostSpace, Kokkos::MemoryTraits<Kokkos::Unmanaged>> h(v.data(), v.size());
  if (!v.empty()) Kokkos::deep_copy(Kokkos::subview(d, std::make_pair(std::size_t(0), v.size())), h);
  return d;
}

// (n, 3) coordinates held row after row in a host vector, on the device.
VecView vectors_to_device(const std::vector<real>& xyz, int n, const char* label) {
  VecView d(std::string(label), static_cast<std::size_t>(n));
  const Kokkos::View<const real* [3], HostSpace, Kokkos::MemoryTraits<Kokkos::Unmanaged>> h(xyz.data(), n);
  Kokkos::deep_copy(d, h);
  return d;
}

std::vector<int> own_points(const GatheredGrains& g, int rank, const std::vector<int>& rows) {
  auto own = g.find_own(rank, rows);
  for (const int q : own)
    if (q < 0) throw NumericalError("membrane: an owned grain is missing from the grains gathered around it");
  return own;
}

// First cells (owned, uncertified) recomputed from the grains gathered inside their certificate
// balls; their sides and volumes replace those of `first` (cells ks), fixed(k) = 1.
void recompute_first(LaguerreTessellator& tess, Tessellation& out, const GatheredGrains& g, const std::vector<int>& ks,
                     const std::vector<int>& rows, const AllowedSides& allowed, const std::array<real, 3>& lo,
                     const std::array<real, 3>& hi, int rank, Tessellation& first, const IntView& fixed) {
  const int n = static_cast<int>(ks.size());
  TessellationInput in;
  in.x = vectors_to_device(g.x, g.n, "kdem::membrane::gathered_x");
  in.radius = to_device(g.r, "kdem::membrane::gathered_r");
  in.n_points = g.n;
  in.cells = to_device(own_points(g, rank, rows), "kdem::membrane::gathered_cells");
  in.n_cells = n;
  const auto rows_d = to_device(rows, "kdem::membrane::fix_rows");
  const auto ks_d = to_device(ks, "kdem::membrane::fix_cells");
  IntView mask("kdem::membrane::fix_mask", static_cast<std::size_t>(n));
  Kokkos::parallel_for(
      "kdem::boundary::membrane_fix_masks", Kokkos::RangePolicy<ExecSpace>(0, n),
      KOKKOS_LAMBDA(const int q) { mask(q) = allowed(rows_d(q)); });
  in.side_mask = mask;
  in.lo = lo;
  in.hi = hi;
  TessellationOptions opt;
  opt.stop_when_interior = true;
  tess.compute(in, opt, out);
  const auto sides = first.sides, sides_new = out.sides;
  const auto vol = first.volume, vol_new = out.volume;
  Kokkos::parallel_for(
      "kdem::boundary::membrane_fix_first", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(const int q) {
        const int k = ks_d(q);
        sides(k) = sides_new(q);
        vol(k) = vol_new(q);
        fixed(k) = 1;
      });
}

// Second cells of the owned grains `rows` (first cells `firsts`) recomputed from the gathered
// grains and their imaginary grains (one per side in the owner's payload); adds their face areas
// to the aux columns and returns their face sums. Keeps the input for VTK.
std::vector<double> recompute_second(LaguerreTessellator& tess, Tessellation& out, const GatheredGrains& g,
                                     const std::vector<int>& rows, const std::vector<int>& firsts,
                                     const std::array<real, 3>& lo, const std::array<real, 3>& hi, int rank,
                                     const RealView& volume_first,
                                     const Kokkos::View<real**, Kokkos::LayoutRight, MemSpace>& aux, int col,
                                     TessellationInput& keep_in, IntView& keep_side) {
  const int n = static_cast<int>(rows.size());
  std::vector<real> px(g.x.begin(), g.x.end()), pr(g.r.begin(), g.r.end());
  std::vector<int> side;
  for (int q = 0; q < g.n; ++q) {
    const int m = g.payload[static_cast<std::size_t>(q)];
    for (int s = 0; s < 6; ++s) {
      if (!((m >> s) & 1)) continue;
      const real r = g.r[static_cast<std::size_t>(q)];
      for (int c = 0; c < 3; ++c) px.push_back(imaginary_coordinate(g.x[static_cast<std::size_t>(q) * 3 + c], c, r, s));
      pr.push_back(r);
      side.push_back(s);
    }
  }
  const int np = static_cast<int>(pr.size());
  TessellationInput in;
  in.x = vectors_to_device(px, np, "kdem::membrane::gathered_x2");
  in.radius = to_device(pr, "kdem::membrane::gathered_r2");
  in.n_points = np;
  in.cells = to_device(own_points(g, rank, rows), "kdem::membrane::gathered_cells2");
  in.n_cells = n;
  in.lo = lo;
  in.hi = hi;
  TessellationOptions opt;
  opt.faces = TessellationOptions::Faces::neighbours_from;
  opt.face_min_neighbour = g.n;
  tess.compute(in, opt, out);
  keep_in = in;
  keep_side = to_device(side, "kdem::membrane::gathered_side");
  FaceForceKernel k(in.cells, to_device(firsts, "kdem::membrane::gathered_first"), volume_first, out, in.x, in.radius,
                    keep_side, aux, col, g.n);
  k.aux_row = to_device(rows, "kdem::membrane::gathered_rows");
  return k.sum(n, "kdem::boundary::membrane_gathered_face_areas");
}

}  // namespace

MembraneStage::MembraneStage(MembraneSettings s) : settings_(std::move(s)) {
  const std::string at = settings_.where.empty() ? std::string("membrane") : settings_.where;
  if (settings_.update_every < 1)
    throw InputError(at + ".update_every: expected an integer >= 1, got " + std::to_string(settings_.update_every));
  for (int d = 0; d < 3; ++d) {
    if (!settings_.container_auto && !(settings_.hi[d] > settings_.lo[d]))
      throw InputError(at + ".container[" + std::to_string(d) + "]: expected [lo, hi] with lo < hi");
    if (!(settings_.reach[d] > 0))
      throw InputError(at + ".reach[" + std::to_string(d) + "]: expected a positive distance");
  }
  for (const char* v : {"time", "step", "dt", "phase_time", "phase_step"}) vars_.define(v, 0.0);
  for (int d = 0; d < 3; ++d) set_pressure(d, settings_.pressure[d], at + ".pressure[" + std::to_string(d) + "]");
}

MembraneStage::~MembraneStage() = default;

void MembraneStage::set_pressure(int axis, const MembranePressure& p, const std::string& where) {
  if (axis < 0 || axis > 2) throw InputError(where + ": axis must be 0, 1 or 2");
  if (p.kind == MembranePressure::Kind::value && !std::isfinite(p.value))
    throw InputError(where + ": the pressure is not a finite number");
  expr_where_[axis] = where;
  if (p.kind == MembranePressure::Kind::expression && compiled_)
    expr_[axis] = Expression(p.expression, where, vars_);
  else
    expr_[axis] = Expression();
  if ((settings_.pressure[axis].kind == MembranePressure::Kind::none) != (p.kind == MembranePressure::Kind::none))
    dirty_ = true;
  settings_.pressure[axis] = p;
}

void MembraneStage::start_phase(const Simulation& sim) {
  phase_time0_ = sim.time();
  phase_step0_ = sim.current_step();
}

void MembraneStage::compile(const Simulation& sim) {
  if (compiled_) return;
  // The walls' variables hold the scene's [variables] already; without walls they are defined here.
  if (const auto* walls = sim.find_stage<WallStageBase>())
    for (const auto& kv : walls->variables().values()) vars_.define(kv.first, kv.second);
  else
    define_scene_variables(vars_, sim.scene_variables(), "the membrane pressures");
  compiled_ = true;
  for (int d = 0; d < 3; ++d)
    if (settings_.pressure[d].kind == MembranePressure::Kind::expression)
      expr_[d] = Expression(settings_.pressure[d].expression, expr_where_[d], vars_);
}

void MembraneStage::evaluate_pressures(const Simulation& sim) {
  compile(sim);
  // The walls' variables first. The wall stage refreshes its variables only while a servo runs
  // (at the end of a step), so the current wall state is read here, and time, step, dt,
  // phase_time and phase_step are set after them: the walls' copies are a step old, and after a
  // restart they are those of the set-up (time 0), which would break the bit-for-bit restart of
  // a pressure expression of time.
  if (const auto* walls = sim.find_stage<WallStageBase>()) {
    for (const auto& kv : walls->variables().values()) vars_.set(kv.first, kv.second);
    for (int k = 0; k < walls->wall_count(); ++k) {
      const std::string& n = walls->spec(k).name;
      vars_.set(n + "_position", walls->position(k));
      vars_.set(n + "_pos", walls->position(k));
      vars_.set(n + "_force", walls->normal_force(k));
      vars_.set(n + "_stress", walls->stress(k));
      vars_.set(n + "_contacts", walls->contacts(k));
    }
    vars_.set("mean_wall_stress", walls->mean_stress());
    // The sample's strain and volume figures (copied from the walls' variables), computed now
    // when a pressure expression reads one.
    const auto& names = sample_variable_names();
    bool reads_sample = false;
    for (int d = 0; d < 3; ++d)
      if (!expr_[d].empty())
        for (const std::string& v : expr_[d].used_variables())
          reads_sample = reads_sample || std::find(names.begin(), names.end(), v) != names.end();
    if (reads_sample) fill_sample_variables(sim, vars_);
  }
  vars_.set("time", sim.time());
  vars_.set("step", static_cast<double>(sim.current_step()));
  vars_.set("dt", sim.dt());
  vars_.set("phase_time", sim.time() - phase_time0_);
  vars_.set("phase_step", static_cast<double>(sim.current_step() - phase_step0_));
  for (int d = 0; d < 3; ++d) {
    const MembranePressure& p = settings_.pressure[d];
    if (!settings_.enabled || p.kind == MembranePressure::Kind::none)
      pressure_now_[d] = 0;
    else if (p.kind == MembranePressure::Kind::value)
      pressure_now_[d] = p.value;
    else
      pressure_now_[d] = expr_[d].eval();
  }
}

void MembraneStage::share_extents(Simulation& sim) const {
  WallStageBase* walls = sim.find_stage<WallStageBase>();
  if (!walls) return;
  for (int d = 0; d < 3; ++d)
    walls->set_membrane_extent(d, active_at_update_[d] && sample_volume_ > 0 ? grain_extent(d) : real(0));
}

void MembraneStage::save_state(StateWriter& w) const {
  std::vector<std::int64_t> kinds;
  std::vector<double> values;
  for (int d = 0; d < 3; ++d) {
    kinds.push_back(static_cast<std::int64_t>(settings_.pressure[d].kind));
    values.push_back(settings_.pressure[d].value);
    w.attribute("pressure_expression_" + std::to_string(d), settings_.pressure[d].expression);
  }
  w.write("pressure_kind", kinds);
  w.write("pressure_value", values);
  w.attribute("enabled", static_cast<std::int64_t>(settings_.enabled));
  w.write("flags", std::vector<std::int64_t>{dirty_, idle_, last_update_in_setup_, active_at_update_[0],
                                             active_at_update_[1], active_at_update_[2]});
  w.attribute("last_update_step", static_cast<std::int64_t>(last_update_step_));
  w.attribute("phase_time0", phase_time0_);
  w.attribute("phase_step0", static_cast<std::int64_t>(phase_step0_));
  w.write("pressure_now", std::vector<double>(pressure_now_.begin(), pressure_now_.end()));
  std::vector<double> fig(side_area_.begin(), side_area_.end());
  for (const auto& v : side_vec_) fig.insert(fig.end(), v.begin(), v.end());
  fig.push_back(sample_volume_);
  fig.insert(fig.end(), grain_lo_.begin(), grain_lo_.end());
  fig.insert(fig.end(), grain_hi_.begin(), grain_hi_.end());
  fig.insert(fig.end(), axis_moment_.begin(), axis_moment_.end());
  w.write("figures", fig);
  w.write("counts", std::vector<std::int64_t>{faces_, boundary_grains_, uncertified_, updates_});
}

void MembraneStage::load_state(StateReader& r) {
  const auto kinds = r.read_ints("pressure_kind");
  const auto values = r.read_doubles("pressure_value");
  const auto flags = r.read_ints("flags");
  const auto now = r.read_doubles("pressure_now");
  const auto fig = r.read_doubles("figures");
  const auto counts = r.read_ints("counts");
  if (kinds.size() != 3 || values.size() != 3 || flags.size() != 6 || now.size() != 3 || fig.size() != 40 ||
      counts.size() != 4)
    throw InputError("checkpoint: membrane state has the wrong size (incompatible kdem version)");
  for (int d = 0; d < 3; ++d) {
    MembranePressure p;
    if (kinds[d] < 0 || kinds[d] > 2) throw InputError("checkpoint: membrane pressure kind out of range");
    p.kind = static_cast<MembranePressure::Kind>(kinds[d]);
    p.value = values[d];
    p.expression = r.attribute_string("pressure_expression_" + std::to_string(d));
    const std::string where =
        expr_where_[d].empty() ? "checkpoint: membrane.pressure[" + std::to_string(d) + "]" : expr_where_[d];
    set_pressure(d, p, where);
    pressure_now_[d] = now[d];
  }
  settings_.enabled = r.attribute_int("enabled") != 0;
  dirty_ = flags[0] != 0;
  idle_ = flags[1] != 0;
  last_update_in_setup_ = flags[2] != 0;
  for (int d = 0; d < 3; ++d) active_at_update_[d] = flags[3 + d] != 0;
  last_update_step_ = static_cast<long>(r.attribute_int("last_update_step"));
  phase_time0_ = r.attribute_double("phase_time0");
  phase_step0_ = static_cast<long>(r.attribute_int("phase_step0"));
  for (int s = 0; s < 6; ++s) side_area_[s] = fig[s];
  for (int c = 0; c < 3; ++c)
    for (int s = 0; s < 6; ++s) side_vec_[c][s] = fig[6 + 6 * c + s];
  sample_volume_ = fig[24];
  for (int d = 0; d < 3; ++d) {
    grain_lo_[d] = fig[25 + d];
    grain_hi_[d] = fig[28 + d];
  }
  for (int c = 0; c < 9; ++c) axis_moment_[c] = fig[31 + c];
  faces_ = static_cast<long>(counts[0]);
  boundary_grains_ = static_cast<long>(counts[1]);
  uncertified_ = static_cast<long>(counts[2]);
  updates_ = static_cast<long>(counts[3]);
}

void MembraneStage::on_rebuild(Simulation& sim) {
  if (aux_col_ < 0) aux_col_ = sim.particles().add_aux("membrane:area", 9);
}

std::size_t MembraneStage::memory_bytes() const {
  return tess_.memory_bytes() + first_.memory_bytes() + second_.memory_bytes() + gather_tess_.memory_bytes() +
         fixed1_.memory_bytes() + second_g_.memory_bytes() +
         (participants_.span() + imag_offset_.span() + boundary_cells_.span() + imag_side_.span() +
          seed_offset_.span() + seed_count_.span() + fixed_first_.span() + replaced_.span() + owner_sides_.span()) *
             sizeof(int) +
         (points_x_.span() + points_r_.span()) * sizeof(real);
}

std::vector<std::string> MembraneStage::thermo_columns() const {
  std::vector<std::string> c;
  for (const char* s : side_names) c.push_back(std::string("membrane_") + s + "_force");
  c.push_back("membrane_faces");
  c.push_back("membrane_grains");
  return c;
}

real MembraneStage::side_force(int side) const {
  const int d = side / 2;
  const real sign = (side % 2) ? real(1) : real(-1);
  return pressure_now_[d] * sign * side_vec_[d][side];
}

Vec3 MembraneStage::net_force() const {
  Vec3 f;
  for (int side = 0; side < 6; ++side) {
    const real p = pressure_now_[side / 2];
    f.x -= p * side_vec_[0][side];
    f.y -= p * side_vec_[1][side];
    f.z -= p * side_vec_[2][side];
  }
  return f;
}

void MembraneStage::thermo_values(Simulation&, ThermoValues& row) {
  for (int s = 0; s < 6; ++s) row.emplace_back(std::string("membrane_") + side_names[s] + "_force", side_force(s));
  row.emplace_back("membrane_faces", static_cast<double>(faces_));
  row.emplace_back("membrane_grains", static_cast<double>(boundary_grains_));
}

void MembraneStage::apply(Simulation& sim) {
  on_rebuild(sim);
  evaluate_pressures(sim);
  std::array<bool, 3> active;
  for (int d = 0; d < 3; ++d)
    active[d] = settings_.enabled && settings_.pressure[d].kind != MembranePressure::Kind::none;
  if (active != active_at_update_) dirty_ = true;
  // All pressures zero (an expression that switches the membrane on later): no tessellation,
  // and a fresh one as soon as a pressure becomes non-zero.
  if (pressure_now_[0] == 0 && pressure_now_[1] == 0 && pressure_now_[2] == 0) {
    if (!idle_) {
      idle_ = true;
      dirty_ = true;
      sample_volume_ = 0;
      share_extents(sim);
    }
    return;
  }
  idle_ = false;
  // Updates at steps that are multiples of update_every (a fixed schedule, the same after a
  // restart), and whenever the membrane changed (axes, switched on).
  const long step = sim.current_step();
  // (The forces of setup() are at the positions before the first drift: step 0 updates again.)
  if (dirty_ || (step % settings_.update_every == 0 && (step != last_update_step_ || last_update_in_setup_)))
    update(sim);
  if (!settings_.enabled) return;
  auto& p = sim.particles();
  const auto f = p.f;
  const auto aux = p.aux;
  const int col = aux_col_;
  const real px = pressure_now_[0], py = pressure_now_[1], pz = pressure_now_[2];
  Kokkos::parallel_for(
      "kdem::boundary::membrane_forces", Kokkos::RangePolicy<ExecSpace>(0, p.n_local), KOKKOS_LAMBDA(const int i) {
        for (int c = 0; c < 3; ++c)
          f(i, c) -= px * aux(i, col + c) + py * aux(i, col + 3 + c) + pz * aux(i, col + 6 + c);
      });
}

void MembraneStage::refresh(Simulation& sim) {
  on_rebuild(sim);
  evaluate_pressures(sim);
  update(sim);
}

// The state one update() passes from phase to phase (grain views, container, participants, the
// first and second passes' inputs and the cells to complete from gathered grains).
struct MembraneStage::UpdateFrame {
  int nl = 0, nt = 0;
  VecView x;
  RealView radius;
  Kokkos::View<real**, Kokkos::LayoutRight, MemSpace> aux;
  int col = -1;
  std::array<bool, 3> active{};
  std::array<real, 3> lo{}, hi{};  // the effective container (every rank the same)
  real max_r = 0;                  // largest radius of this rank's owned and ghost grains
  real r_all = 0;                  // largest radius on any rank
  real reach[3] = {0, 0, 0}, clo[3] = {0, 0, 0}, chi[3] = {0, 0, 0};
  AllowedSides allowed_sides;
  IntView part;  // participants (grains within reach of a side of a membrane axis)
  int npart = 0;
  TessellationInput in;  // first pass
  KnownRegion known;
  bool fast = true;
  std::vector<UncertifiedCell> unreliable;  // ghosts whose first cell is not certified
  std::vector<int> fix_k;                   // owned first cells recomputed from gathered grains
  std::vector<real> cand;                   // possible imaginary grains of unreliable ghosts
  int nim = 0;                              // imaginary grains
  VecView px;                               // real then imaginary points
  RealView pr;
  IntView iside, bcells, bfirst, soff, scnt, ioff;
  int nb = 0;  // owned boundary grains (second cells)
  std::vector<double> sums;
  std::vector<GatherBall> redo_balls;  // B': second cells recomputed from gathered grains
  std::vector<int> redo_rows, redo_first;
};

void MembraneStage::update(Simulation& sim) {
  dirty_ = false;
  last_update_step_ = sim.current_step();
  last_update_in_setup_ = !sim.is_set_up();
  ++updates_;
  auto& p = sim.particles();
  UpdateFrame f;
  f.nl = p.n_local;
  f.nt = p.n_total();
  f.x = p.x;
  f.radius = p.radius;
  f.aux = p.aux;
  f.col = aux_col_;
  bool any = false;
  for (int d = 0; d < 3; ++d) {
    f.active[d] = settings_.enabled && settings_.pressure[d].kind != MembranePressure::Kind::none;
    any = any || f.active[d];
  }
  active_at_update_ = f.active;
  clear_update_results(f);
  struct ShareOnExit {  // every return below: the walls see this update's extents
    const MembraneStage* m;
    Simulation& sim;
    ~ShareOnExit() { m->share_extents(sim); }
  } share_on_exit{this, sim};
  if (!any) return;
  if (!update_container(sim, f)) return;  // no grains anywhere
  select_participants(f);
  if (f.npart == 0) {
    // No membrane cell on this rank; the other ranks' collectives still need it (the gathers of
    // A' and B', then the totals).
    gather_grains_near(sim, {});
    gather_grains_near(sim, {});
    finish_update(sim, std::vector<double>(sums_count, 0.0), 0);
    return;
  }
  first_pass(sim, f);
  complete_first_cells(sim, f);
  make_imaginary_grains(f);
  f.sums.assign(sums_count, 0.0);
  last_gathered_ = false;
  if (f.nb > 0) {
    second_pass(f);
    flag_second_cells(f);
  }
  complete_second_cells(sim, f);
  finish_update(sim, std::move(f.sums), f.nb);
}

void MembraneStage::clear_update_results(const UpdateFrame& f) {
  // Zero the stored areas of every owned grain (grains that left the boundary keep none).
  const auto aux = f.aux;
  const int col = f.col;
  Kokkos::parallel_for(
      "kdem::boundary::membrane_zero", Kokkos::RangePolicy<ExecSpace>(0, f.nl), KOKKOS_LAMBDA(const int i) {
        for (int c = 0; c < 9; ++c) aux(i, col + c) = 0;
      });
  side_area_.fill(0);
  axis_moment_.fill(0);
  for (auto& v : side_vec_) v.fill(0);
  faces_ = boundary_grains_ = uncertified_ = recomputed_ = gathered_ = 0;
  last_valid_ = false;
  sample_volume_ = 0;
}

bool MembraneStage::update_container(Simulation& sim, UpdateFrame& f) {
  // 0. Effective container: the scene's box grown to enclose every grain sphere (all ranks).
  // Every rank must use the same container (the membrane is one surface): a collective.
  std::array<real, 3> sphere_lo, sphere_hi;
  global_grain_extent(sim.particles(), sim.comm(), 1, sphere_lo, sphere_hi);
  for (int d = 0; d < 3; ++d) {
    real a = sphere_lo[d];
    real b = sphere_hi[d];
    grain_lo_[d] = a;
    grain_hi_[d] = b;
    // The scene's box only on membrane axes (elsewhere rigid walls hold the grains' extent).
    if (!settings_.container_auto && f.active[d]) {
      a = std::min(a, settings_.lo[d]);
      b = std::max(b, settings_.hi[d]);
    }
    if (!(b > a)) return false;  // no grains anywhere
    f.lo[d] = a;
    f.hi[d] = b;
  }
  sample_volume_ = (f.hi[0] - f.lo[0]) * (f.hi[1] - f.lo[1]) * (f.hi[2] - f.lo[2]);
  return true;
}

void MembraneStage::select_participants(UpdateFrame& f) {
  const int nt = f.nt;
  const auto radius = f.radius;
  real max_r = 0;
  if (nt > 0)
    Kokkos::parallel_reduce(
        "kdem::boundary::membrane_max_radius", Kokkos::RangePolicy<ExecSpace>(0, nt),
        KOKKOS_LAMBDA(const int i, real& m) {
          if (radius(i) > m) m = radius(i);
        },
        Kokkos::Max<real>(max_r));
  f.max_r = max_r;

  // Participants: grains within reach of a side of a membrane axis.
  // Sides a grain may be a boundary grain of: active axis and within reach of that side.
  AllowedSides& allowed_sides = f.allowed_sides;
  allowed_sides.x = f.x;
  for (int d = 0; d < 3; ++d) {
    f.reach[d] = settings_.reach[d];
    f.clo[d] = f.lo[d];
    f.chi[d] = f.hi[d];
    allowed_sides.clo[d] = f.clo[d];
    allowed_sides.chi[d] = f.chi[d];
    allowed_sides.reach[d] = f.reach[d];
    allowed_sides.act[d] = f.active[d] ? 1 : 0;
  }
  ensure(participants_, nt);
  ensure(participant_sides_, nt);
  const auto part = participants_;
  const auto part_sides = participant_sides_;
  const AllowedSides allowed = allowed_sides;
  int npart = 0;
  Kokkos::parallel_scan(
      "kdem::boundary::membrane_participants", Kokkos::RangePolicy<ExecSpace>(0, nt),
      KOKKOS_LAMBDA(const int i, int& sum, const bool final) {
        const int mask = allowed(i);
        if (mask != 0) {
          if (final) {
            part(sum) = i;
            part_sides(sum) = mask;
          }
          ++sum;
        }
      },
      npart);
  f.part = part;
  f.npart = npart;
}

void MembraneStage::first_pass(Simulation& sim, UpdateFrame& f) {
  // A. First tessellation (participants' cells, every grain a neighbour).
  const int nl = f.nl, npart = f.npart;
  const auto x = f.x;
  const auto part = f.part;
  TessellationInput& in = f.in;
  in.x = x;
  in.radius = f.radius;
  in.n_points = f.nt;
  in.cells = part;
  in.n_cells = npart;
  // Only the allowed sides decide (a cell with no face left on them stops as interior; the
  // tessellation's planar screen skips most such cells without clipping).
  in.side_mask = participant_sides_;
  in.lo = f.lo;
  in.hi = f.hi;
  // A ghost's first cell only serves for its sides (imaginary grains here); one whose certificate
  // ball leaves the known region is not used (A' below), so its search stops as soon as that is
  // sure (TessellationInput::give_up) instead of sweeping the empty space beyond the ghost layer
  // up to the container (the ghosts at the layer's outer edge). Owned cells are computed in full
  // (their balls are gathered).
  f.known = known_region(sim);
  const KnownRegion& known = f.known;
  {
    ensure(give_up_, static_cast<std::size_t>(npart));
    const auto gu = give_up_;
    const real inf = std::numeric_limits<real>::infinity(), tiny = std::numeric_limits<real>::min();
    const real k0 = known.lo[0], k1 = known.lo[1], k2 = known.lo[2];
    const real m0 = known.hi[0], m1 = known.hi[1], m2 = known.hi[2];
    int any_limit = 0;
    Kokkos::parallel_reduce(
        "kdem::boundary::membrane_give_up", Kokkos::RangePolicy<ExecSpace>(0, npart),
        KOKKOS_LAMBDA(const int k, int& n) {
          const int i = part(k);
          real d = inf;
          if (i >= nl) {
            d = math::min(math::min(x(i, 0) - k0, m0 - x(i, 0)),
                          math::min(math::min(x(i, 1) - k1, m1 - x(i, 1)), math::min(x(i, 2) - k2, m2 - x(i, 2))));
          }
          // (inf: everything known; <= 0, a ghost that drifted out of the known region: stop at once)
          gu(k) = d == inf ? real(0) : math::max(d, tiny);
          n += d != inf;
        },
        any_limit);
    if (any_limit > 0) in.give_up = give_up_;
  }
  // (Certificates against the known region are checked below, with every rank's largest radius.)
  TessellationOptions opt;
  opt.stop_when_interior = true;  // only the touched sides matter here
  f.fast = fast_second_;
  if (f.fast) opt.faces = TessellationOptions::Faces::all;  // complete (boundary) cells only: the seeds
  if (reuse_) opt.reuse_skin = real(0.2);                   // (same cells; ghosts that give up: searched)
  Kokkos::Timer timer;
  std::clock_t cpu = std::clock();
  tess_.compute(in, opt, first_);
  cells_reused_ += first_.reused;
  reuse_fallbacks_ += first_.reuse_fallbacks;
  reuse_resets_ += first_.reuse_reset ? 1 : 0;
  Kokkos::fence();
  t_first_ += timer.seconds();
  cpu_first_ += double(std::clock() - cpu) / CLOCKS_PER_SEC;
  cells_first_ += npart;
  f.r_all = std::max<real>(sim.max_radius(), f.max_r);
}

void MembraneStage::complete_first_cells(Simulation& sim, UpdateFrame& f) {
  // A'. Cells whose certificate ball leaves the region where this rank knows every grain (MPI
  // sub-domain faces, periodic seams: boundary/grain_gather.hpp). Owned ones are recomputed from
  // the grains gathered inside their balls (so every owner knows its grains' exact sides); a
  // ghost's cell is not, and such a ghost adds no imaginary grains here: the owned second cells
  // that such a ghost's imaginary grains could reach are recomputed from gathered grains below.
  Kokkos::Timer gather_timer;
  const int nl = f.nl, npart = f.npart;
  std::vector<UncertifiedCell>& unreliable = f.unreliable;
  std::vector<int>& fix_k = f.fix_k;
  {
    std::vector<GatherBall> balls;
    std::vector<int> fix_i;
    for (const auto& u : find_uncertified(first_, f.part, npart, f.x, f.radius, f.known.lo, f.known.hi, f.r_all)) {
      if (u.i < nl) {
        balls.push_back(u.ball);
        fix_k.push_back(u.k);
        fix_i.push_back(u.i);
      } else {
        unreliable.push_back(u);
      }
    }
    const GatheredGrains g = gather_grains_near(sim, balls);  // collective
    ensure(fixed_first_, static_cast<std::size_t>(npart));
    Kokkos::deep_copy(fixed_first_, 0);
    Kokkos::Timer recompute_timer;
    if (!fix_k.empty())
      recompute_first(gather_tess_, fixed1_, g, fix_k, fix_i, f.allowed_sides, f.lo, f.hi, sim.comm().rank(), first_,
                      fixed_first_);
    Kokkos::fence();
    t_recompute_ += recompute_timer.seconds();
    if (!unreliable.empty()) {
      std::vector<int> ks;
      for (const auto& u : unreliable) ks.push_back(u.k);
      const auto list = to_device(ks, "kdem::membrane::unreliable");
      const auto sides1 = first_.sides;
      Kokkos::parallel_for(
          "kdem::boundary::membrane_unreliable_ghosts", Kokkos::RangePolicy<ExecSpace>(0, static_cast<int>(ks.size())),
          KOKKOS_LAMBDA(const int q) { sides1(list(q)) = 0; });
    }
  }
  // Where the unreliable ghosts' imaginary grains could lie: the sides within reach of the ghost
  // (its owner's sides are among them: same position, container and reach), both sides of a
  // periodic membrane axis (a periodic image's owner lies one box length away).
  const auto& box = sim.domain().settings();
  for (const auto& u : unreliable)
    for (int d = 0; d < 3; ++d)
      if (f.active[d])
        for (const real sign : {real(-1), real(1)}) {
          const bool within = sign > 0 ? f.chi[d] - u.ball.x[d] <= f.reach[d] : u.ball.x[d] - f.clo[d] <= f.reach[d];
          if (!within && !box.periodic[d]) continue;
          const int side = 2 * d + (sign > 0 ? 1 : 0);
          for (int c = 0; c < 3; ++c) f.cand.push_back(imaginary_coordinate(u.ball.x[c], c, u.radius, side));
        }
  t_gather_ += gather_timer.seconds();
  uncertified_ = static_cast<long>(fix_k.size());
}

void MembraneStage::make_imaginary_grains(UpdateFrame& f) {
  // B. Imaginary grains: one per (boundary grain, touched allowed side).
  const int nl = f.nl, nt = f.nt, npart = f.npart;
  const auto x = f.x;
  const auto radius = f.radius;
  const auto part = f.part;
  const AllowedSides allowed_sides = f.allowed_sides;
  ensure(imag_offset_, static_cast<std::size_t>(npart) + 1);
  const auto ioff = imag_offset_;
  const auto sides = first_.sides;
  int nim = 0;
  Kokkos::parallel_scan(
      "kdem::boundary::membrane_imaginary_count", Kokkos::RangePolicy<ExecSpace>(0, npart),
      KOKKOS_LAMBDA(const int k, int& sum, const bool final) {
        const int mask = sides(k) & allowed_sides(part(k));
        int c = 0;
        for (int s = 0; s < 6; ++s) c += (mask >> s) & 1;
        if (final) ioff(k) = sum;
        sum += c;
        if (final && k == npart - 1) ioff(npart) = sum;
      },
      nim);
  ensure(points_x_, static_cast<std::size_t>(nt) + nim);
  ensure(points_r_, static_cast<std::size_t>(nt) + nim);
  ensure(imag_side_, static_cast<std::size_t>(nim) + 1);
  const auto px = points_x_;
  const auto pr = points_r_;
  const auto iside = imag_side_;
  Kokkos::parallel_for(
      "kdem::boundary::membrane_copy_points", Kokkos::RangePolicy<ExecSpace>(0, nt), KOKKOS_LAMBDA(const int i) {
        for (int c = 0; c < 3; ++c) px(i, c) = x(i, c);
        pr(i) = radius(i);
      });
  Kokkos::parallel_for(
      "kdem::boundary::membrane_imaginary", Kokkos::RangePolicy<ExecSpace>(0, npart), KOKKOS_LAMBDA(const int k) {
        const int i = part(k);
        const int mask = sides(k) & allowed_sides(i);
        int q = nt + ioff(k);
        for (int s = 0; s < 6; ++s) {
          if (!((mask >> s) & 1)) continue;
          for (int c = 0; c < 3; ++c) px(q, c) = imaginary_coordinate(x(i, c), c, radius(i), s);
          pr(q) = radius(i);
          iside(q - nt) = s;
          ++q;
        }
      });
  // Owned boundary grains (their second cells carry the membrane faces).
  ensure(boundary_cells_, static_cast<std::size_t>(npart));
  ensure(boundary_first_, static_cast<std::size_t>(npart));
  ensure(seed_offset_, static_cast<std::size_t>(npart));
  ensure(seed_count_, static_cast<std::size_t>(npart));
  const auto bcells = boundary_cells_;
  const auto bfirst = boundary_first_;
  const auto soff = seed_offset_, scnt = seed_count_;
  const auto foff = first_.face_offset, fcnt = first_.face_count;
  const bool fast = f.fast;
  int nb = 0;
  Kokkos::parallel_scan(
      "kdem::boundary::membrane_boundary_cells", Kokkos::RangePolicy<ExecSpace>(0, npart),
      KOKKOS_LAMBDA(const int k, int& sum, const bool final) {
        const int i = part(k);
        if (i < nl && ioff(k + 1) > ioff(k)) {
          if (final) {
            bcells(sum) = i;
            bfirst(sum) = k;
            if (fast) {
              soff(sum) = foff(k);
              scnt(sum) = fcnt(k);
            }
          }
          ++sum;
        }
      },
      nb);
  f.nim = nim;
  f.px = px;
  f.pr = pr;
  f.iside = iside;
  f.ioff = ioff;
  f.bcells = bcells;
  f.bfirst = bfirst;
  f.soff = soff;
  f.scnt = scnt;
  f.nb = nb;
}

void MembraneStage::second_pass(UpdateFrame& f) {
  // Second tessellation: owned boundary grains with the imaginary grains added.
  const int nt = f.nt;
  TessellationInput in2 = f.in;
  in2.side_mask = IntView();  // (first pass only)
  in2.give_up = RealView();
  // The container of the second tessellation is grown on membrane axes: the outermost grains'
  // faces with their imaginary grains lie on the first container's sides (x_i + R_i = hi), and
  // must cut the cell rather than coincide with a container face.
  for (int d = 0; d < 3; ++d)
    if (f.active[d]) {
      in2.lo[d] -= 4 * f.max_r;
      in2.hi[d] += 4 * f.max_r;
    }
  in2.x = f.px;
  in2.radius = f.pr;
  in2.n_points = nt + f.nim;
  in2.cells = f.bcells;
  in2.n_cells = f.nb;
  TessellationOptions opt2;
  opt2.faces = TessellationOptions::Faces::neighbours_from;
  opt2.face_min_neighbour = nt;
  Kokkos::Timer timer;
  std::clock_t cpu = std::clock();
  if (f.fast) {
    // Each cell = its first cell's real planes (exactly the real grains that can cut it, the
    // first cell being certified) clipped by the imaginary grains, the only ones searched.
    // Within the first container this is the second tessellation's cell; a cell reaching out
    // of it (a side it touches but is beyond reach of) makes the whole pass fall back.
    TessellationInput in3 = in2;
    in3.search_begin = nt;
    in3.seed_offset = f.soff;
    in3.seed_count = f.scnt;
    in3.seed_neighbor = first_.face_neighbor;
    in3.tight_check = true;
    in3.tight_lo = f.lo;
    in3.tight_hi = f.hi;
    tess_.compute(in3, opt2, second_);
    last_in3_ = in3;
    if (second_.outside > 0) {
      ++fallbacks_;
      tess_.compute(in2, opt2, second_);
    }
  } else {
    tess_.compute(in2, opt2, second_);
  }
  last_in2_ = in2;
  last_opt2_ = opt2;
  last_fast_ = f.fast;
  last_valid_ = true;
  Kokkos::fence();
  t_second_ += timer.seconds();
  cpu_second_ += double(std::clock() - cpu) / CLOCKS_PER_SEC;
  cells_second_ += f.nb;
}

void MembraneStage::flag_second_cells(UpdateFrame& f) {
  // B'. Second cells that may lack a grain or an imaginary grain: a first cell recomputed
  // above, or a certificate ball (second cell) that leaves the region where the imaginary grains
  // are known too (an unknown grain's imaginary grain lies 2 R inside the known region, when an
  // unknown grain can lie within reach of that side), or that holds a possible imaginary grain
  // of an unreliable ghost. Their cells come from gathered grains, with the owners' sides.
  Kokkos::Timer gather_timer;
  const int nb = f.nb;
  const real r_all = f.r_all;
  const auto x = f.x;
  const auto radius = f.radius;
  const auto bcells = f.bcells;
  const auto bfirst = f.bfirst;
  std::array<real, 3> klo = f.known.lo, khi = f.known.hi;
  for (int d = 0; d < 3; ++d) {
    if (!f.active[d]) continue;
    if (f.chi[d] - f.reach[d] < klo[d]) klo[d] += 2 * r_all;
    if (f.clo[d] + f.reach[d] > khi[d]) khi[d] -= 2 * r_all;
  }
  const auto cand_d = to_device(f.cand, "kdem::membrane::unreliable_imaginary");
  const int ncand = static_cast<int>(f.cand.size() / 3);
  ensure(replaced_, static_cast<std::size_t>(nb));
  const auto repl = replaced_;
  const auto fixed = fixed_first_;
  const auto rho2 = second_.rho;
  const auto status2 = second_.status;
  const real l0 = klo[0], l1 = klo[1], l2 = klo[2], h0 = khi[0], h1 = khi[1], h2 = khi[2];
  int nrep = 0;
  Kokkos::parallel_reduce(
      "kdem::boundary::membrane_second_certificates", Kokkos::RangePolicy<ExecSpace>(0, nb),
      KOKKOS_LAMBDA(const int b, int& n) {
        const int i = bcells(b);
        int flag = fixed(bfirst(b));
        if (!flag && !(status2(b) & (cell_empty | cell_interior))) {
          const real r = laguerre::search_bound(rho2(b), radius(i), r_all) * real(1 + 1e-9);
          flag = x(i, 0) - r < l0 || x(i, 0) + r > h0 || x(i, 1) - r < l1 || x(i, 1) + r > h1 || x(i, 2) - r < l2 ||
                 x(i, 2) + r > h2;
          for (int c = 0; c < ncand && !flag; ++c) {
            real d2 = 0;
            for (int e = 0; e < 3; ++e) d2 += (cand_d(3 * c + e) - x(i, e)) * (cand_d(3 * c + e) - x(i, e));
            flag = d2 <= r * r;
          }
        }
        repl(b) = flag;
        n += flag;
      },
      nrep);
  if (nrep > 0) {
    // The cells to recompute, with their balls (second certificates: every real or imaginary
    // grain that can cut the cell lies inside; the gather sends a grain when its centre or
    // one of its imaginary grains does), packed on the device (a short list).
    Kokkos::View<real* [5], MemSpace> packed("kdem::membrane::redo", static_cast<std::size_t>(nrep));
    IntView rows("kdem::membrane::redo_rows", static_cast<std::size_t>(nrep));
    IntView firsts("kdem::membrane::redo_first", static_cast<std::size_t>(nrep));
    Kokkos::parallel_scan(
        "kdem::boundary::membrane_redo_list", Kokkos::RangePolicy<ExecSpace>(0, nb),
        KOKKOS_LAMBDA(const int b, int& sum, const bool final) {
          if (!repl(b)) return;
          if (final) {
            const int i = bcells(b);
            rows(sum) = i;
            firsts(sum) = bfirst(b);
            for (int c = 0; c < 3; ++c) packed(sum, c) = x(i, c);
            packed(sum, 3) = rho2(b);
            packed(sum, 4) = radius(i);
          }
          ++sum;
        });
    const auto hp = Kokkos::create_mirror_view_and_copy(HostSpace(), packed);
    const auto hrows = Kokkos::create_mirror_view_and_copy(HostSpace(), rows);
    const auto hfirst = Kokkos::create_mirror_view_and_copy(HostSpace(), firsts);
    for (int q = 0; q < nrep; ++q) {
      GatherBall ball;
      for (int c = 0; c < 3; ++c) ball.x[c] = hp(q, c);
      // The ball holds the points that can cut the cell; the gather below also sends a grain
      // whose imaginary grain (from its owner's sides) lies inside.
      ball.r = laguerre::search_bound(hp(q, 3), hp(q, 4), r_all) * real(1 + 1e-9);
      f.redo_balls.push_back(ball);
      f.redo_rows.push_back(hrows(q));
      f.redo_first.push_back(hfirst(q));
    }
  }
  t_gather_ += gather_timer.seconds();

  // C. Per-grain area vectors and per-side sums.
  FaceForceKernel k(bcells, bfirst, first_.volume, second_, f.px, f.pr, f.iside, f.aux, f.col, f.nt);
  if (nrep > 0) k.skip = repl;
  f.sums = k.sum(nb, "kdem::boundary::membrane_face_areas");
}

void MembraneStage::complete_second_cells(Simulation& sim, UpdateFrame& f) {
  // The second cells of B' from the grains gathered inside their balls (collective).
  Kokkos::Timer gather_timer;
  const int nl = f.nl;
  ensure(owner_sides_, static_cast<std::size_t>(std::max(nl, 1)));
  const auto own = owner_sides_;
  const auto sides1 = first_.sides;
  const auto part = f.part;
  const AllowedSides allowed_sides = f.allowed_sides;
  Kokkos::deep_copy(own, 0);
  Kokkos::parallel_for(
      "kdem::boundary::membrane_owner_sides", Kokkos::RangePolicy<ExecSpace>(0, f.npart), KOKKOS_LAMBDA(const int k) {
        const int i = part(k);
        if (i < nl) own(i) = sides1(k) & allowed_sides(i);
      });
  const GatheredGrains g = gather_grains_near(sim, f.redo_balls, own, /*payload_imaginary=*/true);
  recomputed_ = static_cast<long>(f.redo_rows.size());
  gathered_ = g.n;
  if (!f.redo_rows.empty()) {
    Kokkos::Timer recompute_timer;
    const auto add = recompute_second(gather_tess_, second_g_, g, f.redo_rows, f.redo_first, last_in2_.lo, last_in2_.hi,
                                      sim.comm().rank(), first_.volume, f.aux, f.col, last_in_g_, g_imag_side_);
    for (int c = 0; c < sums_count; ++c) f.sums[c] += add[c];
    last_opt_g_ = last_opt2_;
    last_opt_g_.face_min_neighbour = g.n;
    last_gathered_ = true;
    t_recompute_ += recompute_timer.seconds();
  }
  t_gather_ += gather_timer.seconds();
}

void MembraneStage::finish_update(Simulation& sim, std::vector<double> sums, int nb) {
  // Totals over ranks (thermo, tests): one collective per update.
  sums.push_back(static_cast<double>(nb));
  sums.push_back(static_cast<double>(uncertified_));
  sums.push_back(static_cast<double>(recomputed_));
  sums.push_back(static_cast<double>(gathered_));
  sim.comm().sum_in_place(sums);
  for (int s = 0; s < 6; ++s) {
    for (int c = 0; c < 3; ++c) side_vec_[c][s] = sums[3 * s + c];
    side_area_[s] = ((s % 2) ? 1.0 : -1.0) * sums[3 * s + s / 2];
  }
  faces_ = static_cast<long>(sums[sums_faces]);
  sample_volume_ -= sums[sums_cut];
  for (int c = 0; c < 9; ++c) axis_moment_[c] = sums[sums_moment + c];
  boundary_grains_ = static_cast<long>(sums[sums_count]);
  uncertified_ = static_cast<long>(sums[sums_count + 1]);
  recomputed_ = static_cast<long>(sums[sums_count + 2]);
  gathered_ = static_cast<long>(sums[sums_count + 3]);
  if (uncertified_ > 0 || recomputed_ > 0) ++gather_updates_;
  (void)axis_names;
}

bool MembraneStage::vtk_polygons(const Simulation&, std::vector<double>& points,
                                 std::vector<std::vector<std::int64_t>>& polygons,
                                 std::vector<std::pair<std::string, std::vector<double>>>& cell_fields) const {
  std::vector<double> normal, area, side, pressure, force;
  auto host = [](const auto& v) { return Kokkos::create_mirror_view_and_copy(HostSpace(), v); };
  // One pass: the local second cells (less those recomputed from gathered grains), then those.
  auto add_faces = [&](const TessellationOptions& o, const IntView& sides_of, const IntView& skip, int n_cells) {
    const auto off = host(vtk_faces_.face_offset), cnt = host(vtk_faces_.face_count);
    const auto nbr = host(vtk_faces_.face_neighbor), voff = host(vtk_faces_.face_vertex_offset);
    const auto vcnt = host(vtk_faces_.face_vertex_count), iside = host(sides_of);
    const auto fa = host(vtk_faces_.face_area);
    const auto fn = host(vtk_faces_.face_normal), vx = host(vtk_faces_.face_vertex);
    const auto hskip = host(skip);
    const int n_real = o.face_min_neighbour;
    for (int k = 0; k < n_cells; ++k) {
      if (hskip.extent(0) > 0 && hskip(k)) continue;
      for (int q = off(k); q < off(k) + cnt(k); ++q) {
        const int s = iside(nbr(q) - n_real);
        const double p = pressure_now_[s / 2];
        std::vector<std::int64_t> poly;
        for (int c = voff(q); c < voff(q) + vcnt(q); ++c) {
          poly.push_back(static_cast<std::int64_t>(points.size() / 3));
          for (int d = 0; d < 3; ++d) points.push_back(vx(c, d));
        }
        polygons.push_back(std::move(poly));
        for (int d = 0; d < 3; ++d) normal.push_back(fn(q, d));
        area.push_back(fa(q));
        side.push_back(s);
        pressure.push_back(p);
        for (int d = 0; d < 3; ++d) force.push_back(-p * fa(q) * fn(q, d));
      }
    }
  };
  if (last_valid_ && !idle_ && settings_.enabled) {
    TessellationOptions o = last_opt2_;
    o.polygons = true;
    if (last_fast_) {
      vtk_tess_.compute(last_in3_, o, vtk_faces_);
      if (vtk_faces_.outside > 0) vtk_tess_.compute(last_in2_, o, vtk_faces_);
    } else {
      vtk_tess_.compute(last_in2_, o, vtk_faces_);
    }
    add_faces(o, imag_side_, last_gathered_ ? replaced_ : IntView(), last_in2_.n_cells);
    if (last_gathered_) {
      TessellationOptions og = last_opt_g_;
      og.polygons = true;
      vtk_tess_.compute(last_in_g_, og, vtk_faces_);
      add_faces(og, g_imag_side_, IntView(), last_in_g_.n_cells);
    }
  }
  cell_fields = {{"normal", std::move(normal)},
                 {"area", std::move(area)},
                 {"side", std::move(side)},
                 {"pressure", std::move(pressure)},
                 {"force", std::move(force)}};
  return true;
}

std::unique_ptr<MembraneStage> make_membrane_stage(const MembraneSettings& s) {
  return std::make_unique<MembraneStage>(s);
}

}  // namespace kdem
