#include "boundary/group_drive.hpp"

#include <cmath>
#include <sstream>

#include "boundary/scene_variables.hpp"
#include "core/error.hpp"

namespace kdem {

namespace {

const char* const drive_clock[] = {"time", "phase_time", "dt"};

std::string format_time(double t) {
  std::ostringstream o;
  o.precision(10);
  o << t;
  return o.str();
}

void define_drive_variables(ExpressionVariables& vars, const SceneVariables& scene) {
  for (const char* v : drive_clock) vars.define(v, 0.0);
  define_scene_variables(vars, scene, "a group drive (time, phase_time or dt)");
}

}  // namespace

GroupMotion constant_group_motion(const GroupMotionSpec& spec) {
  GroupMotion gm;
  if (spec.fixed) {
    gm.set_velocity = true;
    gm.set_angular_velocity = true;
  }
  if (spec.velocity) {
    gm.set_velocity = true;
    gm.velocity = *spec.velocity;
  }
  if (spec.angular_velocity) {
    gm.set_angular_velocity = true;
    gm.angular_velocity = *spec.angular_velocity;
  }
  return gm;
}

GroupDrives::GroupDrives(const SceneVariables& scene) { define_drive_variables(vars_, scene); }

void GroupDrives::check(const GroupDrive& drive, const SceneVariables& scene) {
  ExpressionVariables vars;
  define_drive_variables(vars, scene);
  for (const DriveComponent& c : drive.axis)
    if (c.kind == DriveComponent::Kind::expression) Expression(c.expression, c.where, vars);
}

void GroupDrives::set(Simulation& sim, std::size_t k, const GroupDrive& drive, const GroupMotion& base) {
  if (active_.size() < sim.groups().size()) active_.resize(sim.groups().size());
  Active& a = active_.at(k);
  for (int d = 0; d < 3; ++d)
    a.expr[d] = drive.axis[d].kind == DriveComponent::Kind::expression
                    ? Expression(drive.axis[d].expression, drive.axis[d].where, vars_)
                    : Expression();
  a.drive = drive;
  a.base = base;
  a.on = true;
  sim.set_group_motion(k, base);
}

void GroupDrives::clear(std::size_t k) {
  if (k < active_.size()) active_[k] = Active();
}

bool GroupDrives::empty() const {
  for (const Active& a : active_)
    if (a.on) return false;
  return true;
}

double GroupDrives::eval(const Expression& e, double t, long step) {
  vars_.set("time", t);
  vars_.set("phase_time", t - phase_start_);
  const double v = e.eval();
  if (!std::isfinite(v))
    throw NumericalError("step " + std::to_string(step) + ": " + e.key() + ": the expression \"" + e.text() + "\" is " +
                         (std::isnan(v) ? "NaN" : "infinite") + " at time " + format_time(t) + " s");
  return v;
}

void GroupDrives::update(Simulation& sim, double t0, double t1) {
  vars_.set("dt", sim.dt());
  for (std::size_t k = 0; k < active_.size(); ++k) {
    const Active& a = active_[k];
    if (!a.on) continue;
    GroupMotion m = a.base;
    m.set_velocity = false;
    m.velocity_axes = 0;
    double v[3] = {0, 0, 0};
    for (int d = 0; d < 3; ++d) {
      const DriveComponent& c = a.drive.axis[d];
      if (c.kind == DriveComponent::Kind::free) continue;
      m.velocity_axes |= 1 << d;
      if (c.kind == DriveComponent::Kind::number)
        v[d] = a.drive.displacement ? 0.0 : c.value;
      else if (a.drive.displacement)
        v[d] = (eval(a.expr[d], t1, sim.current_step()) - eval(a.expr[d], t0, sim.current_step())) / (t1 - t0);
      else
        v[d] = eval(a.expr[d], 0.5 * (t0 + t1), sim.current_step());
    }
    m.set_velocity = m.velocity_axes != 0;
    m.velocity = Vec3{v[0], v[1], v[2]};
    sim.set_group_motion(k, m);
  }
}

GroupDrives& group_drives(Simulation& sim) {
  if (auto* d = dynamic_cast<GroupDrives*>(sim.group_driver())) return *d;
  auto d = std::make_unique<GroupDrives>(sim.scene_variables());
  GroupDrives& ref = *d;
  sim.set_group_driver(std::move(d));
  return ref;
}

}  // namespace kdem
