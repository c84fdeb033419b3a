#pragma once
// Driven groups ([[group]] and [[phase.group]] velocity / displacement with expressions of
// time, docs/scenes.md "[[group]]"): the host side of a time-dependent group motion. Each step
// the Simulation asks for the velocity held over a time window [t0, t1] (core/simulation.hpp,
// GroupDriver); per component:
//   free                 not prescribed (the grains' own dynamics)
//   velocity number      v = the number (m/s)
//   velocity expression  v = f((t0 + t1) / 2)
//   displacement number  v = 0 (held where it is)
//   displacement expr.   v = (u(t1) - u(t0)) / (t1 - t0): over a drift the grains move by
//                        u(t_n+1) - u(t_n), so from the start of the drive by u(t) - u(t_start)
// Expressions (boundary/expression.hpp) read `time` (run time, s), `phase_time` (time since the
// current [[phase]] began; the run time without phases), `dt` and the scene's [variables]; they
// are evaluated on the host, a few times per step, never per grain.
#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "boundary/expression.hpp"
#include "core/scene_variables.hpp"
#include "core/simulation.hpp"
#include "core/vec3.hpp"

namespace kdem {

struct DriveComponent {
  enum class Kind { free, number, expression };
  Kind kind = Kind::free;
  double value = 0;        // Kind::number
  std::string expression;  // Kind::expression
  std::string where;       // "file:line:col: group[k].velocity[d]" for messages
};

// A group's translational drive: velocities (m/s) or displacements (m), per component.
struct GroupDrive {
  bool displacement = false;
  std::array<DriveComponent, 3> axis;
};

// A group's motion as a scene gives it ([[group]] or [[phase.group]]).
struct GroupMotionSpec {
  bool fixed = false;               // velocity = "fixed": zero velocity and spin
  std::optional<Vec3> velocity;     // constant velocity, every component held
  std::optional<GroupDrive> drive;  // per-component velocity or displacement
  std::optional<Vec3> angular_velocity;
  // The motion with none of the above is a group that only names grains.
};

// The scene's constant part of a motion (fixed, constant velocity, spin) as GroupMotion.
GroupMotion constant_group_motion(const GroupMotionSpec& spec);

class GroupDrives final : public GroupDriver {
 public:
  explicit GroupDrives(const SceneVariables& scene);
  // Group k follows `drive` from the next update on (spin as `base` holds it). Throws
  // InputError naming the component's `where` on an expression that does not parse.
  void set(Simulation& sim, std::size_t k, const GroupDrive& drive, const GroupMotion& base);
  // Group k is driven no more (its motion is what set_group_motion gave it).
  void clear(std::size_t k);
  // phase_time counts from this run time (s); 0 until the first phase.
  void start_phase(double time) { phase_start_ = time; }
  bool empty() const;
  void update(Simulation& sim, double t0, double t1) override;

  // Parses every expression of `drive` against the variables of a drive (throws as set does).
  static void check(const GroupDrive& drive, const SceneVariables& scene);

 private:
  struct Active {
    bool on = false;
    GroupDrive drive;
    GroupMotion base;
    std::array<Expression, 3> expr;
  };
  // e at run time t; NumericalError naming the step when the value is not finite.
  double eval(const Expression& e, double t, long step);
  ExpressionVariables vars_;
  std::vector<Active> active_;  // per group index
  double phase_start_ = 0;
};

// The simulation's GroupDrives, installed as its group driver when it has none.
GroupDrives& group_drives(Simulation& sim);

}  // namespace kdem
