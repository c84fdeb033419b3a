#include "boundary/grain_gather.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "boundary/laguerre_cell.hpp"
#include "core/error.hpp"

namespace kdem {

namespace {
GatherStats stats_;
constexpr int fields = 7;  // x, y, z, r, payload, owned index, image code

#if KDEM_HAVE_MPI
// The receive layout of per-rank value counts (for MPI_Allgatherv / MPI_Alltoallv): each rank's
// displacement, and the source rank of every record of `record` values in rank order. `what`
// names the buffer in the error when the total does not fit an int.
struct ReceiveLayout {
  std::vector<int> displs;
  std::vector<int> record_rank;
  std::size_t total = 0;
};
ReceiveLayout receive_layout(const std::vector<int>& counts, int record, const char* what) {
  ReceiveLayout l;
  l.displs.assign(counts.size(), 0);
  long total = 0;
  for (std::size_t r = 0; r < counts.size(); ++r) {
    l.displs[r] = static_cast<int>(total);
    total += counts[r];
  }
  if (total > std::numeric_limits<int>::max()) throw NumericalError(std::string("cell gather: too many ") + what);
  l.total = static_cast<std::size_t>(total);
  for (std::size_t r = 0; r < counts.size(); ++r)
    for (int q = 0; q < counts[r] / record; ++q) l.record_rank.push_back(static_cast<int>(r));
  return l;
}
#endif
}  // namespace

const GatherStats& gather_stats() { return stats_; }

KnownRegion known_region(const Simulation& sim) {
  KnownRegion k;
  const auto& dec = sim.domain().decomposition();
  const auto& box = sim.domain().settings();
  const real reach = sim.interaction_width() - real(0.5) * sim.skin();
  const real inf = std::numeric_limits<real>::infinity();
  for (int d = 0; d < 3; ++d) {
    k.lo[d] = (!dec.at_global_lo(d) || box.periodic[d]) ? dec.sub_lo[d] - reach : -inf;
    k.hi[d] = (!dec.at_global_hi(d) || box.periodic[d]) ? dec.sub_hi[d] + reach : inf;
  }
  return k;
}

std::vector<UncertifiedCell> find_uncertified(const Tessellation& t, const IntView& cells, int n_cells,
                                              const VecView& x, const RealView& radius, const std::array<real, 3>& lo,
                                              const std::array<real, 3>& hi, real r_max, real extra) {
  std::vector<UncertifiedCell> out;
  if (n_cells <= 0) return out;
  const auto rho = t.rho;
  const auto status = t.status;
  const bool use_cells = cells.extent(0) > 0;
  const real l0 = lo[0], l1 = lo[1], l2 = lo[2], h0 = hi[0], h1 = hi[1], h2 = hi[2];
  Kokkos::View<int*, MemSpace> list("kdem::boundary::uncertified_list", static_cast<std::size_t>(n_cells));
  RealView ball("kdem::boundary::uncertified_ball", static_cast<std::size_t>(n_cells));
  int n = 0;
  Kokkos::parallel_scan(
      "kdem::boundary::find_uncertified", Kokkos::RangePolicy<ExecSpace>(0, n_cells),
      KOKKOS_LAMBDA(const int k, int& sum, const bool final) {
        if (status(k) & (cell_interior | cell_empty)) return;
        const int i = use_cells ? cells(k) : k;
        const real b = laguerre::search_bound(rho(k), radius(i), r_max) + extra;
        const bool out_of = x(i, 0) - b < l0 || x(i, 0) + b > h0 || x(i, 1) - b < l1 || x(i, 1) + b > h1 ||
                            x(i, 2) - b < l2 || x(i, 2) + b > h2;
        if (!out_of) return;
        if (final) {
          list(sum) = k;
          ball(sum) = b;
        }
        ++sum;
      },
      n);
  if (n == 0) return out;
  const auto hl = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(list, std::make_pair(0, n)));
  const auto hb = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(ball, std::make_pair(0, n)));
  // Centres: the cells' points (a short list: copy those rows only).
  VecView centre("kdem::boundary::uncertified_centre", static_cast<std::size_t>(n));
  RealView rad("kdem::boundary::uncertified_radius", static_cast<std::size_t>(n));
  IntView pts("kdem::boundary::uncertified_point", static_cast<std::size_t>(n));
  {
    const auto l = list;
    Kokkos::parallel_for(
        "kdem::boundary::uncertified_centres", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(const int q) {
          const int i = use_cells ? cells(l(q)) : l(q);
          for (int c = 0; c < 3; ++c) centre(q, c) = x(i, c);
          rad(q) = radius(i);
          pts(q) = i;
        });
  }
  const auto hc = Kokkos::create_mirror_view_and_copy(HostSpace(), centre);
  const auto hrad = Kokkos::create_mirror_view_and_copy(HostSpace(), rad);
  const auto hpts = Kokkos::create_mirror_view_and_copy(HostSpace(), pts);
  out.resize(static_cast<std::size_t>(n));
  for (int q = 0; q < n; ++q) {
    auto& u = out[static_cast<std::size_t>(q)];
    u.k = hl(q);
    u.i = hpts(q);
    u.radius = hrad(q);
    for (int c = 0; c < 3; ++c) u.ball.x[c] = hc(q, c);
    // Relative margin for the rounding of the bound and of the positions.
    u.ball.r = hb(q) * real(1 + 1e-9);
  }
  return out;
}

std::vector<int> GatheredGrains::find_own(int my_rank, const std::vector<int>& owned) const {
  std::vector<std::pair<int, int>> mine;  // (owned index, point), sorted
  for (int q = 0; q < n; ++q)
    if (rank[static_cast<std::size_t>(q)] == my_rank && image[static_cast<std::size_t>(q)] == 0)
      mine.emplace_back(index[static_cast<std::size_t>(q)], q);
  std::sort(mine.begin(), mine.end());
  std::vector<int> out;
  out.reserve(owned.size());
  for (const int i : owned) {
    const auto it = std::lower_bound(mine.begin(), mine.end(), std::make_pair(i, -1));
    out.push_back(it != mine.end() && it->first == i ? it->second : -1);
  }
  return out;
}

namespace {

// 1. Every rank's balls (x, y, z, r, four doubles each) and the rank each came from (a collective).
void allgather_balls(const Comm& comm, const std::vector<GatherBall>& balls, std::vector<double>& all_balls,
                     std::vector<int>& ball_rank) {
  std::vector<double> mine;
  for (const auto& b : balls) mine.insert(mine.end(), {b.x[0], b.x[1], b.x[2], b.r});
  if (comm.parallel()) {
#if KDEM_HAVE_MPI
    std::vector<int> counts(comm.size());
    const int mine_count = static_cast<int>(mine.size());
    MPI_Allgather(&mine_count, 1, MPI_INT, counts.data(), 1, MPI_INT, comm.handle());
    ReceiveLayout layout = receive_layout(counts, 4, "certificate balls");
    all_balls.resize(layout.total);
    MPI_Allgatherv(mine.data(), mine_count, MPI_DOUBLE, all_balls.data(), counts.data(), layout.displs.data(),
                   MPI_DOUBLE, comm.handle());
    ball_rank = std::move(layout.record_rank);
#endif
  } else {
    all_balls = mine;
    ball_rank.assign(balls.size(), 0);
  }
}

// 2. A hash grid over the balls (cell size = the largest ball radius): a point is tested
// against the balls of its cell and the 26 around it.
struct BallGrid {
  real h = 0;
  std::array<real, 3> blo, bhi;
  std::array<std::int64_t, 3> nc;
  std::vector<std::pair<std::int64_t, int>> keyed;  // (cell key, ball), sorted
  void cell_of(const real* p, std::int64_t* c) const {
    for (int d = 0; d < 3; ++d) c[d] = static_cast<std::int64_t>(std::floor((p[d] - blo[d]) / h));
  }
};

BallGrid make_ball_grid(const std::vector<double>& all_balls, int nb) {
  BallGrid grid;
  real& h = grid.h;
  auto& blo = grid.blo;
  auto& bhi = grid.bhi;
  auto& nc = grid.nc;
  h = 0;
  blo.fill(std::numeric_limits<real>::infinity());
  bhi.fill(-std::numeric_limits<real>::infinity());
  for (int q = 0; q < nb; ++q) {
    const double* b = &all_balls[static_cast<std::size_t>(q) * 4];
    h = std::max<real>(h, b[3]);
    for (int d = 0; d < 3; ++d) {
      blo[d] = std::min<real>(blo[d], b[d] - b[3]);
      bhi[d] = std::max<real>(bhi[d], b[d] + b[3]);
    }
  }
  if (!(h > 0)) h = 1;  // balls of radius 0 (hold their centres only): any cell size
  for (;;) {
    double cells = 1;
    for (int d = 0; d < 3; ++d) {
      nc[d] = static_cast<std::int64_t>(std::floor((bhi[d] - blo[d]) / h)) + 1;
      cells *= static_cast<double>(nc[d]);
    }
    if (cells < 1e15) break;
    h *= 2;
  }
  auto& keyed = grid.keyed;
  keyed.resize(static_cast<std::size_t>(nb));
  for (int q = 0; q < nb; ++q) {
    std::int64_t c[3];
    grid.cell_of(&all_balls[static_cast<std::size_t>(q) * 4], c);
    keyed[static_cast<std::size_t>(q)] = {(c[2] * nc[1] + c[1]) * nc[0] + c[0], q};
  }
  std::sort(keyed.begin(), keyed.end());
  return grid;
}

// 3. This rank's owned grains (and periodic images; with payload_imaginary also their imaginary
// grains) inside some rank's ball: per destination rank, one record of `fields` doubles per grain
// image, once per rank.
std::vector<std::vector<double>> select_grains(const Simulation& sim, const BallGrid& grid,
                                               const std::vector<double>& all_balls, const std::vector<int>& ball_rank,
                                               const IntView& payload, bool payload_imaginary) {
  const Particles& p = sim.particles();
  const int nl = p.n_local;
  const auto sub = std::make_pair(0, nl);
  const auto hx = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(p.x, sub, Kokkos::ALL));
  const auto hr = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(p.radius, sub));
  Kokkos::View<int*, HostSpace> hp("kdem::boundary::gather_payload", payload.extent(0) > 0 ? nl : 0);
  if (payload.extent(0) > 0 && nl > 0) Kokkos::deep_copy(hp, Kokkos::subview(payload, sub));
  const auto& box = sim.domain().settings();
  int shifts = 1;
  for (int d = 0; d < 3; ++d)
    if (box.periodic[d]) shifts *= 3;
  const int nranks = sim.comm().size();
  std::vector<std::vector<double>> send(static_cast<std::size_t>(nranks));
  std::vector<int> stamp(static_cast<std::size_t>(nranks), -1);
  const auto& blo = grid.blo;
  const auto& bhi = grid.bhi;
  const auto& nc = grid.nc;
  const auto& keyed = grid.keyed;
  // The balls (of any rank) holding the point q: the grain (image `s`, centre pos) goes to
  // their ranks, once per rank.
  auto visit = [&](const real* q, const real* pos, int i, int s, int serial) {
    for (int d = 0; d < 3; ++d)
      if (!(q[d] >= blo[d] && q[d] <= bhi[d])) return;
    std::int64_t c[3];
    grid.cell_of(q, c);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const std::int64_t cx = c[0] + dx, cy = c[1] + dy, cz = c[2] + dz;
          if (cx < 0 || cy < 0 || cz < 0 || cx >= nc[0] || cy >= nc[1] || cz >= nc[2]) continue;
          const std::int64_t key = (cz * nc[1] + cy) * nc[0] + cx;
          auto it = std::lower_bound(keyed.begin(), keyed.end(), std::make_pair(key, -1));
          for (; it != keyed.end() && it->first == key; ++it) {
            const int r = ball_rank[static_cast<std::size_t>(it->second)];
            if (stamp[static_cast<std::size_t>(r)] == serial) continue;
            const double* b = &all_balls[static_cast<std::size_t>(it->second) * 4];
            const double ex = q[0] - b[0], ey = q[1] - b[1], ez = q[2] - b[2];
            if (ex * ex + ey * ey + ez * ez > b[3] * b[3]) continue;
            stamp[static_cast<std::size_t>(r)] = serial;
            auto& out = send[static_cast<std::size_t>(r)];
            out.insert(out.end(), {pos[0], pos[1], pos[2], hr(i), static_cast<double>(hp.extent(0) > 0 ? hp(i) : 0),
                                   static_cast<double>(i), static_cast<double>(s)});
          }
        }
  };
  const bool imaginary = payload_imaginary && hp.extent(0) > 0;
  int serial = 0;
  for (int i = 0; i < nl; ++i)
    for (int s = 0; s < shifts; ++s, ++serial) {
      real pos[3] = {hx(i, 0), hx(i, 1), hx(i, 2)};
      int code = s;
      for (int d = 0; d < 3; ++d) {
        if (!box.periodic[d]) continue;
        const int k = code % 3;  // 0, 1, 2 -> 0, +L, -L
        code /= 3;
        const real L = box.hi[d] - box.lo[d];
        pos[d] += k == 0 ? real(0) : (k == 1 ? L : -L);
      }
      visit(pos, pos, i, s, serial);
      if (!imaginary) continue;
      // Its imaginary grains (the receiver makes them the same way: membrane_stage.cpp).
      const int mask = hp(i);
      for (int side = 0; side < 6; ++side) {
        if (!((mask >> side) & 1)) continue;
        real q[3];
        for (int c = 0; c < 3; ++c) q[c] = imaginary_coordinate(pos[c], c, hr(i), side);
        visit(q, pos, i, s, serial);
      }
    }
  return send;
}

// 4. Exchange (each rank receives what lies in its balls, a collective): the records and the
// rank each came from.
void exchange_grains(const Comm& comm, std::vector<std::vector<double>>& send, std::vector<double>& recv,
                     std::vector<int>& recv_rank) {
  if (comm.parallel()) {
#if KDEM_HAVE_MPI
    const int nranks = comm.size();
    std::vector<int> scount(nranks), rcount(nranks), sdispl(nranks, 0);
    std::vector<double> sbuf;
    for (int r = 0; r < nranks; ++r) {
      if (send[r].size() > static_cast<std::size_t>(std::numeric_limits<int>::max() / 2))
        throw NumericalError("cell gather: too many grains to send");
      scount[r] = static_cast<int>(send[r].size());
      sdispl[r] = static_cast<int>(sbuf.size());
      sbuf.insert(sbuf.end(), send[r].begin(), send[r].end());
    }
    MPI_Alltoall(scount.data(), 1, MPI_INT, rcount.data(), 1, MPI_INT, comm.handle());
    ReceiveLayout layout = receive_layout(rcount, fields, "grains to receive");
    recv.resize(layout.total);
    MPI_Alltoallv(sbuf.data(), scount.data(), sdispl.data(), MPI_DOUBLE, recv.data(), rcount.data(),
                  layout.displs.data(), MPI_DOUBLE, comm.handle());
    recv_rank = std::move(layout.record_rank);
#endif
  } else {
    recv = std::move(send[0]);
    recv_rank.assign(recv.size() / fields, 0);
  }
}

// The received records as GatheredGrains.
GatheredGrains unpack_grains(const std::vector<double>& recv, std::vector<int> recv_rank) {
  GatheredGrains g;
  g.n = static_cast<int>(recv_rank.size());
  g.x.resize(static_cast<std::size_t>(g.n) * 3);
  g.r.resize(static_cast<std::size_t>(g.n));
  g.payload.resize(static_cast<std::size_t>(g.n));
  g.index.resize(static_cast<std::size_t>(g.n));
  g.image.resize(static_cast<std::size_t>(g.n));
  g.rank = std::move(recv_rank);
  for (int q = 0; q < g.n; ++q) {
    const double* v = &recv[static_cast<std::size_t>(q) * fields];
    const auto u = static_cast<std::size_t>(q);
    for (int d = 0; d < 3; ++d) g.x[u * 3 + d] = v[d];
    g.r[u] = v[3];
    g.payload[u] = static_cast<int>(v[4]);
    g.index[u] = static_cast<int>(v[5]);
    g.image[u] = static_cast<int>(v[6]);
  }
  return g;
}

}  // namespace

GatheredGrains gather_grains_near(const Simulation& sim, const std::vector<GatherBall>& balls, const IntView& payload,
                                  bool payload_imaginary) {
  const Comm& comm = sim.comm();
  const std::int64_t total_balls = comm.sum(static_cast<std::int64_t>(balls.size()));
  if (total_balls == 0) return GatheredGrains();
  Kokkos::Timer timer;
  std::vector<double> all_balls;
  std::vector<int> ball_rank;
  allgather_balls(comm, balls, all_balls, ball_rank);
  const BallGrid grid = make_ball_grid(all_balls, static_cast<int>(ball_rank.size()));
  Kokkos::Timer select_timer;
  auto send = select_grains(sim, grid, all_balls, ball_rank, payload, payload_imaginary);
  stats_.select_seconds += select_timer.seconds();
  std::vector<double> recv;
  std::vector<int> recv_rank;
  exchange_grains(comm, send, recv, recv_rank);
  GatheredGrains g = unpack_grains(recv, std::move(recv_rank));
  ++stats_.gathers;
  stats_.balls += static_cast<long>(balls.size());
  stats_.grains += g.n;
  stats_.seconds += timer.seconds();
  return g;
}
}  // namespace kdem
