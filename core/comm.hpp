#pragma once
// The ranks a simulation runs on. Built with MPI, a Comm wraps MPI_COMM_WORLD once MPI is
// initialised; without MPI (or before MPI_Init) it is the single rank, and every reduction is
// the identity. All collectives of kdem go through here, each with its reason at the call site.
#include <cstdint>
#include <vector>

#include "core/kdem_config.hpp"

#if KDEM_HAVE_MPI
#include <mpi.h>
#endif

namespace kdem {

class Comm {
 public:
  // The world communicator (single rank when MPI is absent or not initialised).
  static Comm world();
  static Comm self();

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool is_root() const { return rank_ == 0; }
  bool parallel() const { return size_ > 1; }

  double sum(double v) const;
  double max(double v) const;
  double min(double v) const;
  std::int64_t sum(std::int64_t v) const;
  std::int64_t max(std::int64_t v) const;
  std::int64_t min(std::int64_t v) const;
  int sum(int v) const { return static_cast<int>(sum(static_cast<std::int64_t>(v))); }
  void sum_in_place(std::vector<double>& v) const;
  void barrier() const;

  // Wall-clock seconds this process spent in kdem's collectives (the reductions and barriers
  // above, when they call MPI), and how many; process-wide, host clock, for the time shares
  // of Simulation::step_times(). Point-to-point exchanges are timed by Domain.
  static double collective_seconds();
  static long collective_calls();

#if KDEM_HAVE_MPI
  MPI_Comm handle() const { return comm_; }
#endif

 private:
  Comm() = default;
  int rank_ = 0;
  int size_ = 1;
#if KDEM_HAVE_MPI
  MPI_Comm comm_ = MPI_COMM_SELF;
  bool active_ = false;  // false: behave as one rank without calling MPI
#endif
};

}  // namespace kdem
