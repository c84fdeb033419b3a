#pragma once
// Contact-network figures behind the packing measures (boundary/packing_measures.hpp), measured
// at thermo rows only from the current state, as the contact moment (contact/contact_moment.hpp):
// the law is evaluated on a copy of the history with no time increment, so the measurement
// changes nothing. Over the grain-grain pairs in contact (r < R_i + R_j; a pair with a ghost
// partner counts 1/2 on each of the two owners, so the sums over ranks count every contact once):
//   contacts        sum of the weights
//   sliding         weight of the contacts at the Coulomb limit: |F_t| >= (1 - 1e-9) mu |F_n|
//                   (a frictionless pair, mu = 0, counts as sliding)
//   force_sum       sum of |F| (the law's total force on the pair, normal + tangential)
//   fabric[6]       sum of n_a n_b: xx, yy, zz, xy, xz, yz (n the unit normal)
// and per owned grain the number of its grain-grain contacts (grain_contacts, integers: each
// pair adds 1 to its owned grains; the order of the additions does not change an integer sum).
#include <array>

#include "contact/contact_geometry.hpp"
#include "core/math.hpp"

namespace kdem {

struct ContactFabric {
  double contacts = 0;
  double sliding = 0;
  double force_sum = 0;
  std::array<double, 6> fabric{};
};

// The contact-network sums, in order (contact/contact_network.hpp's reduction after the moment).
enum ContactFabricSum : int {
  fabric_contacts = 0,
  fabric_sliding,
  fabric_force,
  fabric_nn,
  fabric_sum_count = fabric_nn + 6
};

// Adds one contact of weight wgt to the sums m[fabric_sum_count]: cf the law's force on a, n the
// unit normal, mu the pair's friction coefficient.
KOKKOS_INLINE_FUNCTION void add_contact_fabric(double* m, const double wgt, const ContactForce& cf, const Vec3& n,
                                               const real mu) {
  const double fn = math::abs(dot(cf.force, n));
  const double ft = math::sqrt(norm2(cf.tangential));
  m[fabric_contacts] += wgt;
  if (ft >= (1.0 - 1e-9) * mu * fn) m[fabric_sliding] += wgt;
  m[fabric_force] += wgt * math::sqrt(norm2(cf.force));
  m[fabric_nn + 0] += wgt * n.x * n.x;
  m[fabric_nn + 1] += wgt * n.y * n.y;
  m[fabric_nn + 2] += wgt * n.z * n.z;
  m[fabric_nn + 3] += wgt * n.x * n.y;
  m[fabric_nn + 4] += wgt * n.x * n.z;
  m[fabric_nn + 5] += wgt * n.y * n.z;
}

}  // namespace kdem
