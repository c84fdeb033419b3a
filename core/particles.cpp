#include "core/particles.hpp"

#include <algorithm>

#include "core/math.hpp"

namespace kdem {

namespace {
template <class V>
void grow(V& view, int n) {
  if (static_cast<int>(view.extent(0)) < n) Kokkos::resize(view, n);
}
}  // namespace

void Particles::reserve(int n) {
  if (n <= capacity()) return;
  // Grow geometrically so that ghost creation and migration do not reallocate every rebuild.
  const int cap = n + n / 4 + 16;
  grow(x, cap);
  grow(v, cap);
  grow(w, cap);
  grow(f, cap);
  grow(torque, cap);
  grow(radius, cap);
  grow(mass, cap);
  grow(inertia, cap);
  grow(material, cap);
  grow(tag, cap);
  grow(group_mask, cap);
  grow(x_at_build, cap);
  if (aux.extent(1) > 0) Kokkos::resize(aux, cap, aux.extent(1));
}

int Particles::add_aux(const std::string& name, int count) {
  const int first = aux_columns();
  aux_fields_.emplace_back(name, first);
  Kokkos::resize(aux, std::max<std::size_t>(x.extent(0), 1), static_cast<std::size_t>(first + count));
  return first;
}

void Particles::reserve_ghosts(int n) {
  if (n <= static_cast<int>(ghost_source.extent(0))) return;
  const int cap = n + n / 4 + 16;
  grow(ghost_source, cap);
  grow(ghost_shift, cap);
}

std::size_t Particles::memory_bytes() const {
  const std::size_t c = static_cast<std::size_t>(capacity());
  const std::size_t g = ghost_source.extent(0);
  return aux.span() * sizeof(real) +
         c * (6 * 3 * sizeof(real) + 3 * sizeof(real) + sizeof(int) + sizeof(tag_t) + sizeof(std::uint32_t)) +
         g * (sizeof(int) + 3 * sizeof(real));
}

void GrainSet::resize(std::size_t n) {
  for (auto* vec : {&x, &y, &z, &radius, &vx, &vy, &vz, &wx, &wy, &wz}) vec->resize(n, 0.0);
  material.resize(n, 0);
  tag.resize(n, 0);
}

void load_grains(Particles& p, const GrainSet& g, const std::vector<real>& densities) {
  const int n = static_cast<int>(g.size());
  p.n_local = 0;
  p.n_ghost = 0;
  p.reserve(n);
  auto hx = Kokkos::create_mirror_view(p.x);
  auto hv = Kokkos::create_mirror_view(p.v);
  auto hw = Kokkos::create_mirror_view(p.w);
  auto hr = Kokkos::create_mirror_view(p.radius);
  auto hm = Kokkos::create_mirror_view(p.mass);
  auto hI = Kokkos::create_mirror_view(p.inertia);
  auto hmat = Kokkos::create_mirror_view(p.material);
  auto htag = Kokkos::create_mirror_view(p.tag);
  for (int i = 0; i < n; ++i) {
    hx(i, 0) = g.x[i];
    hx(i, 1) = g.y[i];
    hx(i, 2) = g.z[i];
    hv(i, 0) = g.vx[i];
    hv(i, 1) = g.vy[i];
    hv(i, 2) = g.vz[i];
    hw(i, 0) = g.wx[i];
    hw(i, 1) = g.wy[i];
    hw(i, 2) = g.wz[i];
    const real r = g.radius[i];
    hr(i) = r;
    const real m = densities.at(static_cast<std::size_t>(g.material[i])) * (4.0 / 3.0) * math::pi * r * r * r;
    hm(i) = m;
    hI(i) = 0.4 * m * r * r;
    hmat(i) = g.material[i];
    htag(i) = g.tag[i];
  }
  Kokkos::deep_copy(p.x, hx);
  Kokkos::deep_copy(p.v, hv);
  Kokkos::deep_copy(p.w, hw);
  Kokkos::deep_copy(p.radius, hr);
  Kokkos::deep_copy(p.mass, hm);
  Kokkos::deep_copy(p.inertia, hI);
  Kokkos::deep_copy(p.material, hmat);
  Kokkos::deep_copy(p.tag, htag);
  Kokkos::deep_copy(p.f, 0.0);
  Kokkos::deep_copy(p.torque, 0.0);
  Kokkos::deep_copy(p.group_mask, 0u);
  p.n_local = n;
}

}  // namespace kdem
