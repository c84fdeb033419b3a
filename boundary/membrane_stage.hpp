#pragma once
// The membrane stage (PHYSICS.md "Membrane boundary", after the seed's FixMembraneGran): a
// flexible confining membrane at pressure p_axis that follows the sample.
//
// An update (every `update_every` steps, and whenever the set of membrane axes changes):
//  0. effective container = the scene's box grown to enclose every grain sphere (all ranks);
//     participants = owned and ghost grains whose centre lies within reach[d] of a side of a
//     membrane axis d (the seed's distx/y/z; grains deep inside, and so MPI sub-domain faces
//     inside the sample, make no membrane forces).
//  A. first tessellation (boundary/laguerre_tessellation.hpp) of the participants, every owned
//     and ghost grain acting as a neighbour: a grain whose cell touches container side s of a
//     membrane axis (and that lies within reach of s) is a boundary grain of s; only those sides
//     are asked for, and a cell shown not to touch them in the sides' planes (the tessellation's
//     planar screen) or left without a face on them stops early;
//  B. one imaginary grain of the same radius at x_i + 2 R_i e_s per (boundary grain, side), and a
//     second tessellation of the owned boundary grains with the imaginary grains added (faces
//     with imaginary neighbours only are returned);
//  C. for every real-imaginary face (area a, unit normal n_f from real to imaginary) of side s on
//     axis d: S_d(i) += a n_f, kept per grain in 9 aux columns "membrane:area" (so they follow
//     the grain through rebuilds and migration).
// MPI (and periodic seams): a cell whose certificate ball leaves the region where this rank
// knows every grain is completed from the grains gathered inside it (boundary/grain_gather.hpp):
// owned first cells (so owners know their grains' exact sides), and owned second cells whose
// first cell was completed, whose ball leaves the region where imaginary grains are known, or
// that a ghost with an uncertified first cell (it adds no imaginary grains here) could reach.
// Every step: F_i += -sum_d p_d S_d(i) with the current pressures (p > 0 compresses), so between
// updates the last face areas are reused with the pressures of the step (expressions, phases).
//
// Pressure expressions (muparser) see time, step, dt, phase_time, phase_step and, when the scene
// has walls, every wall variable (docs/scenes.md: W_position, W_force, mean_wall_stress, ...), so
// a membrane can take over from walls that a phase moves away: "xhi_position > 1 ? 100e3 : 0".
//
// Sample volume (for the average stress, boundary/sample_stress.hpp): the Laguerre cells of all
// grains fill the container, and the membrane cuts the boundary cells, so the volume inside the
// membrane is V_container - sum over boundary cells (V_first - V_second) (every rank adds its
// owned boundary cells; one value per update). On an axis without membrane the container is the
// grains' extent (centre +- radius), the sample between rigid walls there.
//
// Checkpoints (save_state/load_state): the pressures and enabled flag (phases change them), the
// update schedule (last update step, pending retessellation, the axes of the last update), the
// phase clock, the last pressures and every figure of the last update; the per-grain area sums
// are the aux columns "membrane:area" that the checkpoint code saves with the grains. A restart
// thus continues bit-for-bit, also between two updates.
//
// Thermo: membrane_<side>_force = p_d sum_faces a (n_f . e_s) over the faces of side s (e_s the
// outward axis direction; compression positive: the force the membrane exerts inwards),
// membrane_faces, membrane_grains (boundary grains, first tessellation), all summed over ranks.
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "boundary/expression.hpp"
#include "boundary/laguerre_tessellation.hpp"
#include "boundary/membrane_settings.hpp"
#include "core/simulation.hpp"
#include "core/stage.hpp"

namespace kdem {

class MembraneStage final : public Stage {
 public:
  // Validates the settings (InputError naming settings.where and the key).
  explicit MembraneStage(MembraneSettings s);
  ~MembraneStage() override;

  std::string name() const override { return "membrane"; }
  void on_rebuild(Simulation& sim) override;
  void apply(Simulation& sim) override;
  std::size_t memory_bytes() const override;
  std::vector<std::string> thermo_columns() const override;
  void thermo_values(Simulation& sim, ThermoValues& row) override;

  // Phases / API: change an axis' pressure (kind none removes the membrane from that axis), turn
  // the whole membrane on or off, or start a phase (phase_time / phase_step restart).
  void set_pressure(int axis, const MembranePressure& p, const std::string& where);
  void set_enabled(bool on) {
    if (on != settings_.enabled) dirty_ = true;
    settings_.enabled = on;
  }
  bool enabled() const { return settings_.enabled; }
  void start_phase(const Simulation& sim);
  const MembraneSettings& settings() const { return settings_; }

  // Current pressure of an axis (0 for none), as used in the last apply().
  real pressure(int axis) const { return pressure_now_[axis]; }
  // Figures of the last update (all ranks): sum of a (n_f . e_s) over side s's faces (the
  // projected membrane area), the force per side (compression positive, with the current
  // pressure), the total membrane force vector, counts.
  real projected_area(int side) const { return side_area_[side]; }
  real side_force(int side) const;
  Vec3 net_force() const;
  long faces() const { return faces_; }
  long boundary_grains() const { return boundary_grains_; }
  // MPI (and periodic seams): owned first cells of the last update whose certificate ball left
  // the region where this rank knows every grain (recomputed from gathered grains), owned second
  // cells recomputed from gathered grains, and the grains gathered for them (all ranks); updates
  // since construction that gathered anything.
  long uncertified_cells() const { return uncertified_; }
  long recomputed_cells() const { return recomputed_; }
  long gathered_grains() const { return gathered_; }
  long gather_updates() const { return gather_updates_; }
  long updates() const { return updates_; }
  // Volume inside the membrane at the last update (all ranks); 0 when the membrane is idle.
  double sample_volume() const { return sample_volume_; }
  // The grains' extent (centre +- radius over all ranks) at the last update.
  real grain_extent(int axis) const { return grain_hi_[axis] - grain_lo_[axis]; }
  // True when the last update tessellated (some axis active with a non-zero pressure).
  bool has_surface() const { return sample_volume_ > 0; }
  // True when the membrane held `axis` at its last update (it tessellated, the axis active).
  bool holds_axis(int axis) const { return active_at_update_[axis] && sample_volume_ > 0; }
  // The membrane's share of the sample's average-stress moment, diagonal entry c (N m): sum over
  // faces of p a t n_c^2 (t: distance of the face plane from the grain centre, R_i for a face
  // with the grain's own imaginary grain), with the current pressures.
  double contact_moment(int c) const {
    return pressure_now_[0] * axis_moment_[c] + pressure_now_[1] * axis_moment_[3 + c] +
           pressure_now_[2] * axis_moment_[6 + c];
  }

  void save_state(StateWriter& w) const override;
  void load_state(StateReader& r) override;
  // Seconds spent in the two tessellations (this rank, cumulative), for benchmarks.
  double seconds_first() const { return t_first_; }
  double seconds_second() const { return t_second_; }
  double seconds_gather() const { return t_gather_; }        // certificates, gathers, recomputed cells
  double seconds_recompute() const { return t_recompute_; }  // (of which: the recomputed cells)
  // Process CPU seconds of the two passes (wall time on a shared machine includes waits).
  double cpu_seconds_first() const { return cpu_first_; }
  double cpu_seconds_second() const { return cpu_second_; }
  long cells_first() const { return cells_first_; }
  long cells_second() const { return cells_second_; }
  // Second tessellation: fast (default: each boundary grain's cell is rebuilt from its first
  // cell's real faces and clipped by the imaginary grains only, with a full second tessellation
  // as fallback when a cell reaches outside the first container) or full (every cell searched
  // again among real and imaginary grains). Both give the same faces (tests: 1e-12).
  void set_fast_second(bool on) { fast_second_ = on; }
  long fast_fallbacks() const { return fallbacks_; }
  // First pass: each participant's cell is clipped by the candidates cached at an earlier
  // update while the grains stay within a skin of 0.2 R_max (TessellationOptions::reuse_skin):
  // the same cells bit for bit, without the neighbour search. Off: searched at every update.
  void set_reuse(bool on) { reuse_ = on; }
  long cells_reused() const { return cells_reused_; }        // first cells from their cache
  long reuse_fallbacks() const { return reuse_fallbacks_; }  // caches that did not suffice
  long reuse_resets() const { return reuse_resets_; }        // updates that dropped every cache
  // Force the next apply() to retessellate.
  void request_update() { dirty_ = true; }
  // Retessellate now with the current pressures without adding forces (analysis, benchmarks).
  void refresh(Simulation& sim);
  // The update itself (public: CUDA forbids extended lambdas in private member functions).
  void update(Simulation& sim);
  // The phases of update(), in order (public for the same reason; update() is their only caller):
  // zero this update's results, the effective container (a collective; false when there are no
  // grains), the participants, the first pass, the first cells completed from gathered grains
  // (a collective), the imaginary grains and boundary cells, the second pass, the second cells to
  // complete and the face sums, and those second cells from gathered grains (a collective).
  struct UpdateFrame;
  void clear_update_results(const UpdateFrame& f);
  bool update_container(Simulation& sim, UpdateFrame& f);
  void select_participants(UpdateFrame& f);
  void first_pass(Simulation& sim, UpdateFrame& f);
  void complete_first_cells(Simulation& sim, UpdateFrame& f);
  void make_imaginary_grains(UpdateFrame& f);
  void second_pass(UpdateFrame& f);
  void flag_second_cells(UpdateFrame& f);
  void complete_second_cells(Simulation& sim, UpdateFrame& f);
  // The membrane faces of the last update as polygons, for the VTK "membrane" layer
  // (io/vtk_output.hpp finds this member): this rank's faces, corners in order (counter-clockwise
  // seen from the grain), cell fields normal (3, from the grain to its imaginary grain), area,
  // side (0..5 = xlo..zhi), pressure and force (3, -p a n). Recomputes the last second
  // tessellation with polygons, so only frames that are written pay for them. Empty while the
  // membrane is off or idle.
  bool vtk_polygons(const Simulation& sim, std::vector<double>& points,
                    std::vector<std::vector<std::int64_t>>& polygons,
                    std::vector<std::pair<std::string, std::vector<double>>>& cell_fields) const;

 private:
  void evaluate_pressures(const Simulation& sim);
  void share_extents(Simulation& sim) const;  // the walls' contact areas follow the membrane
  void compile(const Simulation& sim);
  void finish_update(Simulation& sim, std::vector<double> sums, int nb);  // totals over ranks

  MembraneSettings settings_;
  ExpressionVariables vars_;
  std::array<Expression, 3> expr_;
  std::array<std::string, 3> expr_where_;
  bool compiled_ = false;  // expressions are compiled at the first apply (the walls' names known)
  std::array<real, 3> pressure_now_{0, 0, 0};
  int aux_col_ = -1;
  bool dirty_ = true;
  bool idle_ = false;  // every pressure is zero: nothing tessellated
  long last_update_step_ = 0;
  bool last_update_in_setup_ = false;
  std::array<bool, 3> active_at_update_{false, false, false};
  double phase_time0_ = 0;
  long phase_step0_ = 0;

  bool fast_second_ = true;
  long fallbacks_ = 0;
  bool reuse_ = true;
  long cells_reused_ = 0, reuse_fallbacks_ = 0, reuse_resets_ = 0;
  LaguerreTessellator tess_;
  // The last second tessellation's inputs (vtk_polygons recomputes it with polygons).
  TessellationInput last_in2_, last_in3_;
  TessellationOptions last_opt2_;
  bool last_fast_ = false, last_valid_ = false;
  mutable LaguerreTessellator vtk_tess_;
  mutable Tessellation vtk_faces_;
  IntView seed_offset_{"kdem::membrane::seed_offset", 0};
  IntView seed_count_{"kdem::membrane::seed_count", 0};
  Tessellation first_, second_;
  // Work arrays (grown, reused).
  IntView participants_{"kdem::membrane::participants", 0};
  IntView participant_sides_{"kdem::membrane::participant_sides", 0};  // allowed sides per participant
  IntView imag_offset_{"kdem::membrane::imag_offset", 0};
  IntView boundary_cells_{"kdem::membrane::boundary_cells", 0};
  IntView boundary_first_{"kdem::membrane::boundary_first", 0};  // first-tessellation cell of each
  VecView points_x_{"kdem::membrane::points_x", 0};
  RealView points_r_{"kdem::membrane::points_r", 0};
  IntView imag_side_{"kdem::membrane::imag_side", 0};
  // Cells completed from gathered grains (boundary/grain_gather.hpp).
  IntView fixed_first_{"kdem::membrane::fixed_first", 0};  // per participant: first cell recomputed
  IntView replaced_{"kdem::membrane::replaced", 0};        // per boundary cell: second cell recomputed
  IntView owner_sides_{"kdem::membrane::owner_sides", 0};  // per owned grain: its membrane sides
  RealView give_up_{"kdem::membrane::give_up", 0};         // per participant: known distance (ghosts)
  LaguerreTessellator gather_tess_;
  Tessellation fixed1_, second_g_;
  TessellationInput last_in_g_;
  TessellationOptions last_opt_g_;
  IntView g_imag_side_{"kdem::membrane::gathered_side", 0};
  bool last_gathered_ = false;
  long recomputed_ = 0, gathered_ = 0, gather_updates_ = 0;
  double t_gather_ = 0, t_recompute_ = 0;

  std::array<real, 6> side_area_{0, 0, 0, 0, 0, 0};
  std::array<real, 9> axis_moment_{};  // [3 d + c]: sum a t n_c^2 over faces of axis d (last update)
  std::array<real, 6> side_vec_[3]{};  // sum a n_f per side, component c: side_vec_[c][side]
  long faces_ = 0, boundary_grains_ = 0, uncertified_ = 0, updates_ = 0;
  double sample_volume_ = 0;
  std::array<real, 3> grain_lo_{0, 0, 0}, grain_hi_{0, 0, 0};
  double t_first_ = 0, t_second_ = 0, cpu_first_ = 0, cpu_second_ = 0;
  long cells_first_ = 0, cells_second_ = 0;
};

// Builds the stage from scene settings (io/build_simulation).
std::unique_ptr<MembraneStage> make_membrane_stage(const MembraneSettings& s);

}  // namespace kdem
