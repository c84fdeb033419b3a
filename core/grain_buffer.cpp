#include "core/grain_buffer.hpp"

#include <algorithm>
#include <vector>

#include "core/binning.hpp"
#include "core/math.hpp"

namespace kdem {

GrainBuffer pack_grains(const Particles& p, const IntView& index, int n, int axis, real shift) {
  GrainBuffer buf;
  const int n_aux = p.aux_columns();
  const int nr = GrainBuffer::base_reals + n_aux;
  buf.reals = decltype(buf.reals)(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::buffer::reals"), n, nr);
  buf.ints =
      decltype(buf.ints)(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::buffer::ints"), n, GrainBuffer::n_ints);
  buf.count = n;
  const auto x = p.x, v = p.v, w = p.w;
  const auto aux = p.aux;
  const auto radius = p.radius, mass = p.mass, inertia = p.inertia;
  const auto tag = p.tag;
  const auto material = p.material;
  const auto mask = p.group_mask;
  const auto reals = buf.reals;
  const auto ints = buf.ints;
  const auto f = p.f, t = p.torque;
  Kokkos::parallel_for(
      "kdem::core::pack_grains", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(const int k) {
        const int i = index(k);
        for (int d = 0; d < 3; ++d) {
          reals(k, d) = x(i, d) + (d == axis ? shift : real(0));
          reals(k, 3 + d) = v(i, d);
          reals(k, 6 + d) = w(i, d);
        }
        reals(k, 9) = radius(i);
        reals(k, 10) = mass(i);
        reals(k, 11) = inertia(i);
        for (int d = 0; d < 3; ++d) {
          reals(k, 12 + d) = f(i, d);
          reals(k, 15 + d) = t(i, d);
        }
        for (int c = 0; c < n_aux; ++c) reals(k, 18 + c) = aux(i, c);
        ints(k, 0) = tag(i);
        ints(k, 1) = material(i);
        ints(k, 2) = mask(i);
      });
  return buf;
}

void unpack_grains(Particles& p, const GrainBuffer& buf, int first) {
  const int n_aux = p.aux_columns();
  const auto x = p.x, v = p.v, w = p.w;
  const auto aux = p.aux;
  const auto radius = p.radius, mass = p.mass, inertia = p.inertia;
  const auto tag = p.tag;
  const auto material = p.material;
  const auto mask = p.group_mask;
  const auto f = p.f, t = p.torque;
  const auto reals = buf.reals;
  const auto ints = buf.ints;
  Kokkos::parallel_for(
      "kdem::core::unpack_grains", Kokkos::RangePolicy<ExecSpace>(0, buf.count), KOKKOS_LAMBDA(const int k) {
        const int i = first + k;
        for (int d = 0; d < 3; ++d) {
          x(i, d) = reals(k, d);
          v(i, d) = reals(k, 3 + d);
          w(i, d) = reals(k, 6 + d);
          f(i, d) = reals(k, 12 + d);
          t(i, d) = reals(k, 15 + d);
        }
        radius(i) = reals(k, 9);
        mass(i) = reals(k, 10);
        inertia(i) = reals(k, 11);
        for (int c = 0; c < n_aux; ++c) aux(i, c) = reals(k, 18 + c);
        tag(i) = ints(k, 0);
        material(i) = static_cast<int>(ints(k, 1));
        mask(i) = static_cast<std::uint32_t>(ints(k, 2));
      });
}

namespace {

#if KDEM_HAVE_MPI
int mpi_rank_or_null(int r) { return r < 0 ? MPI_PROC_NULL : r; }

// Exchange one flat host array of T with counts first.
template <class T>
std::vector<T> sendrecv(const Comm& comm, const std::vector<T>& out, int to, int from, int tag) {
  MPI_Datatype type = sizeof(T) == sizeof(double) ? MPI_DOUBLE : MPI_INT64_T;
  long long n_out = static_cast<long long>(out.size()), n_in = 0;
  MPI_Sendrecv(&n_out, 1, MPI_LONG_LONG, mpi_rank_or_null(to), tag, &n_in, 1, MPI_LONG_LONG, mpi_rank_or_null(from),
               tag, comm.handle(), MPI_STATUS_IGNORE);
  if (from < 0) n_in = 0;
  std::vector<T> in(static_cast<std::size_t>(n_in));
  MPI_Sendrecv(out.data(), static_cast<int>(n_out), type, mpi_rank_or_null(to), tag + 1, in.data(),
               static_cast<int>(n_in), type, mpi_rank_or_null(from), tag + 1, comm.handle(), MPI_STATUS_IGNORE);
  return in;
}
#endif

template <class V>
std::vector<typename V::value_type> to_host_vector(const V& v) {
  std::vector<typename V::value_type> out(v.span());
  Kokkos::View<typename V::value_type*, HostSpace, Kokkos::MemoryUnmanaged> host(out.data(), out.size());
  Kokkos::View<typename V::value_type*, MemSpace, Kokkos::MemoryUnmanaged> flat(v.data(), v.span());
  Kokkos::deep_copy(host, flat);
  return out;
}

template <class V>
V from_host_vector(const std::vector<typename V::value_type>& data, int rows, int cols, const std::string& label) {
  V v(Kokkos::view_alloc(Kokkos::WithoutInitializing, label), rows, cols);
  Kokkos::View<const typename V::value_type*, HostSpace, Kokkos::MemoryUnmanaged> host(data.data(), data.size());
  Kokkos::View<typename V::value_type*, MemSpace, Kokkos::MemoryUnmanaged> flat(v.data(), v.span());
  Kokkos::deep_copy(flat, host);
  return v;
}

}  // namespace

template <class T>
std::vector<T> sendrecv_values(const Comm& comm, const std::vector<T>& out, int to, int from, int tag) {
  if (to == comm.rank() && from == comm.rank()) return out;
#if KDEM_HAVE_MPI
  return sendrecv(comm, out, to, from, tag);
#else
  (void)tag;
  return {};
#endif
}
template std::vector<double> sendrecv_values(const Comm&, const std::vector<double>&, int, int, int);
template std::vector<std::int64_t> sendrecv_values(const Comm&, const std::vector<std::int64_t>&, int, int, int);

GrainBuffer exchange(const Comm& comm, const GrainBuffer& out, int to, int from, int n_reals, int tag) {
  if (to == comm.rank() && from == comm.rank()) return out;  // periodic image of oneself
  GrainBuffer in;
#if KDEM_HAVE_MPI
  const auto reals = sendrecv(comm, to < 0 ? std::vector<real>{} : to_host_vector(out.reals), to, from, tag);
  const auto ints = sendrecv(comm, to < 0 ? std::vector<std::int64_t>{} : to_host_vector(out.ints), to, from, tag + 2);
  const int n = static_cast<int>(ints.size() / GrainBuffer::n_ints);
  in.reals = from_host_vector<decltype(in.reals)>(reals, n, n_reals, "kdem::buffer::reals");
  in.ints = from_host_vector<decltype(in.ints)>(ints, n, GrainBuffer::n_ints, "kdem::buffer::ints");
  in.count = n;
#else
  (void)comm;
  (void)to;
  (void)from;
  (void)n_reals;
  (void)tag;
#endif
  return in;
}

void exchange_rows(const Comm& comm, const RealRows& send, const HostCopy<RealRows>& send_host, const RealRows& recv,
                   const HostCopy<RealRows>& recv_host, int to, int from, int tag) {
#if KDEM_HAVE_MPI
  static_assert(sizeof(real) == sizeof(double), "ghost rows travel as MPI_DOUBLE");
  if (to >= 0 && send_host.data() != send.data()) Kokkos::deep_copy(send_host, send);
  MPI_Sendrecv(send_host.data(), to < 0 ? 0 : static_cast<int>(send_host.span()), MPI_DOUBLE, mpi_rank_or_null(to), tag,
               recv_host.data(), from < 0 ? 0 : static_cast<int>(recv_host.span()), MPI_DOUBLE, mpi_rank_or_null(from),
               tag, comm.handle(), MPI_STATUS_IGNORE);
  if (from >= 0 && recv_host.data() != recv.data()) Kokkos::deep_copy(recv, recv_host);
#else
  (void)comm;
  (void)send;
  (void)send_host;
  (void)recv;
  (void)recv_host;
  (void)to;
  (void)from;
  (void)tag;
#endif
}

void compact_owned(Particles& p, const IntView& keep) {
  const int n = p.n_local;
  IntView index(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::compact::index"), n);
  int kept = 0;
  Kokkos::parallel_scan(
      "kdem::core::compact_scan", Kokkos::RangePolicy<ExecSpace>(0, n),
      KOKKOS_LAMBDA(const int i, int& k, const bool final) {
        if (!keep(i)) return;
        if (final) index(k) = i;
        ++k;
      },
      kept);
  p.n_ghost = 0;
  if (kept == n) return;
  // Gather through a buffer: the same packing as migration, so no field can be forgotten.
  const GrainBuffer buf = pack_grains(p, index, kept, 0, 0);
  unpack_grains(p, buf, 0);
  p.n_local = kept;
}

void sort_owned_by_cell(Particles& p, real cell) {
  const int n = p.n_local;
  p.n_ghost = 0;
  if (n < 2 || !(cell > 0)) return;
  const auto tag = p.tag;
  // About two grains per cell at most: coarser cells if the sample is sparse (core/binning.hpp,
  // the neighbour list's binning).
  const GrainBins bins = bin_grains(p.x, n, cell, 2.0 * n);
  const int n_cells = bins.n_bins;
  const IntView offsets = bins.offsets, order = bins.items;
  // The fill order within a cell depends on threads: sort each cell by tag (cells are small).
  Kokkos::parallel_for(
      "kdem::core::sort_within_cells", Kokkos::RangePolicy<ExecSpace>(0, n_cells), KOKKOS_LAMBDA(const int c) {
        for (int a = offsets(c) + 1; a < offsets(c + 1); ++a) {
          const int item = order(a);
          const tag_t key = tag(item);
          int b = a - 1;
          while (b >= offsets(c) && tag(order(b)) > key) {
            order(b + 1) = order(b);
            --b;
          }
          order(b + 1) = item;
        }
      });
  const GrainBuffer buf = pack_grains(p, order, n, 0, 0);
  unpack_grains(p, buf, 0);
}

}  // namespace kdem
