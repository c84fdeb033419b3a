#include "core/comm.hpp"

#include <chrono>

namespace kdem {

namespace {
// Only the thread that calls MPI (the main thread) touches these.
double g_collective_seconds = 0;
long g_collective_calls = 0;

struct CollectiveTimer {
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  ~CollectiveTimer() {
    g_collective_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ++g_collective_calls;
  }
};
}  // namespace

double Comm::collective_seconds() { return g_collective_seconds; }
long Comm::collective_calls() { return g_collective_calls; }

Comm Comm::self() { return Comm(); }

Comm Comm::world() {
  Comm c;
#if KDEM_HAVE_MPI
  int initialised = 0, finalised = 0;
  MPI_Initialized(&initialised);
  MPI_Finalized(&finalised);
  if (initialised && !finalised) {
    c.comm_ = MPI_COMM_WORLD;
    c.active_ = true;
    MPI_Comm_rank(MPI_COMM_WORLD, &c.rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &c.size_);
  }
#endif
  return c;
}

#if KDEM_HAVE_MPI
namespace {
template <class T>
T reduce(const Comm& c, bool active, MPI_Comm comm, T v, MPI_Datatype type, MPI_Op op) {
  if (!active || c.size() == 1) return v;
  CollectiveTimer timer;
  T out{};
  MPI_Allreduce(&v, &out, 1, type, op, comm);
  return out;
}
}  // namespace
#define KDEM_REDUCE(v, type, op) reduce(*this, active_, comm_, v, type, op)
#else
#define KDEM_REDUCE(v, type, op) v
#endif

double Comm::sum(double v) const { return KDEM_REDUCE(v, MPI_DOUBLE, MPI_SUM); }
double Comm::max(double v) const { return KDEM_REDUCE(v, MPI_DOUBLE, MPI_MAX); }
double Comm::min(double v) const { return KDEM_REDUCE(v, MPI_DOUBLE, MPI_MIN); }
std::int64_t Comm::sum(std::int64_t v) const { return KDEM_REDUCE(v, MPI_INT64_T, MPI_SUM); }
std::int64_t Comm::max(std::int64_t v) const { return KDEM_REDUCE(v, MPI_INT64_T, MPI_MAX); }
std::int64_t Comm::min(std::int64_t v) const { return KDEM_REDUCE(v, MPI_INT64_T, MPI_MIN); }

void Comm::sum_in_place(std::vector<double>& v) const {
#if KDEM_HAVE_MPI
  if (!active_ || size_ == 1 || v.empty()) return;
  CollectiveTimer timer;
  MPI_Allreduce(MPI_IN_PLACE, v.data(), static_cast<int>(v.size()), MPI_DOUBLE, MPI_SUM, comm_);
#else
  (void)v;
#endif
}

void Comm::barrier() const {
#if KDEM_HAVE_MPI
  if (active_ && size_ > 1) {
    CollectiveTimer timer;
    MPI_Barrier(comm_);
  }
#endif
}

}  // namespace kdem
