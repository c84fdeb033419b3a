#pragma once
// The velocity-Verlet kernels over owned grains (PHYSICS.md "Integration"). Free functions, so
// that the device lambdas live outside any class (CUDA's rule for extended lambdas) and the
// Simulation only sequences them.
#include "core/particles.hpp"
#include "core/simulation.hpp"

namespace kdem::integrator {

// f = m g, torque = 0.
void zero_forces(Particles& p, const Vec3& gravity);
// v += dt/2 f/m, w += dt/2 torque/I. With `check`, also counts grains whose new velocity or
// angular velocity is not finite (the NaN guard, in the same pass) and returns that count.
int half_kick(Particles& p, real dt, bool check);
// Hold a group's prescribed velocity / angular velocity.
void apply_group_motion(Particles& p, const GroupMotion& g);
// x += dt v; returns the largest squared displacement since the last neighbour build.
real drift(Particles& p, real dt);
// half_kick(p, dt, false) then drift(p, dt) in one pass over the grains (the same arithmetic,
// bitwise the same result): for steps without group motion between the two.
// With `reset_gravity`, the same pass then sets f = m g and torque = 0 (zero_forces' values).
real kick_drift(Particles& p, real dt, const Vec3* reset_gravity = nullptr);
// The smallest tag of an owned grain with a non-finite entry of `field` (INT64_MAX if none).
tag_t first_nonfinite(const Particles& p, const VecView& field);

}  // namespace kdem::integrator
