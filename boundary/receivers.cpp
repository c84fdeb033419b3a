#include "boundary/receivers.hpp"

#include <set>

#include "core/error.hpp"
#include "core/math.hpp"
#include "core/simulation.hpp"

namespace kdem {

namespace {

constexpr int sums_per_receiver = 10;  // count, v (3), x (3), f - m g (3)

struct ReceiverSumKernel {
  using value_type = double[];
  unsigned value_count;
  VecView x, v, f;
  RealView mass;
  Kokkos::View<real**, Kokkos::LayoutRight, MemSpace> aux;
  int ref;
  double length[3];  // box length on a periodic axis, 0 on the others
  Kokkos::View<std::uint32_t*, MemSpace> group_mask;
  Kokkos::View<std::uint32_t*, MemSpace> bits;
  int receivers;
  double gx, gy, gz;

  KOKKOS_INLINE_FUNCTION void operator()(const int i, value_type s) const {
    const std::uint32_t mask = group_mask(i);
    for (int r = 0; r < receivers; ++r) {
      if (!(mask & bits(r))) continue;
      double* o = s + r * sums_per_receiver;
      const double m = mass(i);
      o[0] += 1;
      for (int d = 0; d < 3; ++d) {
        o[1 + d] += v(i, d);
        double u = x(i, d) - aux(i, ref + d);
        if (length[d] > 0) u -= length[d] * math::floor(u / length[d] + 0.5);  // nearest image
        o[4 + d] += u;
      }
      o[7] += f(i, 0) - m * gx;
      o[8] += f(i, 1) - m * gy;
      o[9] += f(i, 2) - m * gz;
    }
  }
};

}  // namespace

Receivers::Receivers(Simulation& sim, std::vector<std::string> names, const std::vector<std::string>& where)
    : names_(std::move(names)) {
  std::set<std::string> seen;
  for (std::size_t k = 0; k < names_.size(); ++k) {
    const std::string at = k < where.size() ? where[k] : "output.receivers[" + std::to_string(k) + "]";
    const std::uint32_t bit = sim.group_bit(names_[k]);
    if (bit == 0) {
      std::string known;
      for (const GroupMotion& g : sim.groups()) known += (known.empty() ? "\"" : ", \"") + g.name + "\"";
      throw InputError(at + ": no [[group]] is named \"" + names_[k] +
                       "\" (groups: " + (known.empty() ? std::string("none") : known) + ")");
    }
    if (!seen.insert(names_[k]).second) throw InputError(at + ": receiver \"" + names_[k] + "\" is given twice");
    bits_.push_back(bit);
  }
  Kokkos::View<std::uint32_t*, HostSpace> hbits("kdem::boundary::receiver_bits_host", bits_.size());
  for (std::size_t k = 0; k < bits_.size(); ++k) hbits(k) = bits_[k];
  bits_device_ = Kokkos::create_mirror_view_and_copy(MemSpace(), hbits);
  result_ = Kokkos::View<double*, HostSpace>("kdem::boundary::receiver_sums", bits_.size() * sums_per_receiver);
  ref_col_ = sim.particles().add_aux("receivers:x_ref", 3);
}

void Receivers::take_reference(Simulation& sim) const {
  Particles& p = sim.particles();
  const auto x = p.x;
  const auto aux = p.aux;
  const int c = ref_col_;
  Kokkos::parallel_for(
      "kdem::boundary::receiver_reference", Kokkos::RangePolicy<ExecSpace>(0, p.n_local), KOKKOS_LAMBDA(const int i) {
        for (int d = 0; d < 3; ++d) aux(i, c + d) = x(i, d);
      });
  Kokkos::fence();
}

std::vector<std::string> Receivers::columns() const {
  std::vector<std::string> c = {"step", "time"};
  for (const std::string& n : names_)
    for (const char* q : {"_vx", "_vy", "_vz", "_ux", "_uy", "_uz", "_fx", "_fy", "_fz"}) c.push_back(n + q);
  return c;
}

std::vector<double> Receivers::sums(const Simulation& sim) const {
  const Particles& p = sim.particles();
  const int n = static_cast<int>(names_.size());
  std::vector<double> out(static_cast<std::size_t>(n * sums_per_receiver), 0.0);
  if (p.n_local > 0 && n > 0) {
    ReceiverSumKernel k;
    k.value_count = static_cast<unsigned>(out.size());
    k.x = p.x;
    k.v = p.v;
    k.f = p.f;
    k.mass = p.mass;
    k.aux = p.aux;
    k.ref = ref_col_;
    for (int d = 0; d < 3; ++d)
      k.length[d] = sim.domain().settings().periodic[d] ? static_cast<double>(sim.domain().length(d)) : 0.0;
    k.group_mask = p.group_mask;
    k.bits = bits_device_;
    k.receivers = n;
    const Vec3 g = sim.domain().settings().gravity;
    k.gx = g.x;
    k.gy = g.y;
    k.gz = g.z;
    Kokkos::parallel_reduce("kdem::boundary::receiver_sums", Kokkos::RangePolicy<ExecSpace>(0, p.n_local), k, result_);
    Kokkos::fence();
    for (std::size_t c = 0; c < out.size(); ++c) out[c] = result_(c);
  }
  sim.comm().sum_in_place(out);
  return out;
}

ThermoValues Receivers::row(const Simulation& sim) const {
  const std::vector<double> s = sums(sim);
  const std::vector<std::string> cols = columns();
  ThermoValues row;
  row.reserve(cols.size());
  row.emplace_back(cols[0], static_cast<double>(sim.current_step()));
  row.emplace_back(cols[1], sim.time());
  for (std::size_t r = 0; r < names_.size(); ++r) {
    const double* o = s.data() + r * sums_per_receiver;
    const double count = o[0];
    std::size_t c = 2 + 9 * r;
    for (int d = 0; d < 3; ++d) row.emplace_back(cols[c++], count > 0 ? o[1 + d] / count : 0.0);
    for (int d = 0; d < 3; ++d) row.emplace_back(cols[c++], count > 0 ? o[4 + d] / count : 0.0);
    for (int d = 0; d < 3; ++d) row.emplace_back(cols[c++], o[7 + d]);
  }
  return row;
}

}  // namespace kdem
