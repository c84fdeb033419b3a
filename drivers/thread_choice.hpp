#pragma once
// How many host threads each rank gives Kokkos, and the one console line that says so.
#include <string>
#include <vector>

namespace kdem {

// What the process knows before Kokkos starts.
struct ThreadRequest {
  int cli_threads = 0;                    // --threads N (0: not given)
  std::vector<std::string> kokkos_args;   // --kokkos-* arguments passed through
  const char* omp_num_threads = nullptr;  // OMP_NUM_THREADS (nullptr: unset)
  long grains = 0;                        // grains of the scene (all ranks)
  int ranks = 1;                          // MPI ranks in the job
  int node_ranks = 1;                     // MPI ranks on this node
  long cores = 0;                         // hardware threads of this node (0: unknown)
  bool root = true;                       // rank 0 of the job
};

// The choice. Guarantees: `threads` >= 1 is the thread count each rank runs with; unless the
// user asked for a count (--threads, --kokkos-threads, OMP_NUM_THREADS), node_ranks x threads
// does not exceed `cores` where that is possible (one thread per rank at least) and a rank gets
// at most one thread per 1000 of its grains. `kokkos_args` are the arguments for
// Kokkos::initialize (after argv[0]): the user's --kokkos-* ones, the thread count when kdem
// chose it, and --kokkos-disable-warnings on ranks other than 0 (their warnings repeat rank 0's
// and would interleave with its lines) and on every rank when the node is oversubscribed (kdem's
// own line says so once instead of one Kokkos warning per rank). `line` is what rank 0 prints
// (empty when there is nothing to say: one rank, not oversubscribed).
struct ThreadChoice {
  int threads = 1;
  bool chosen_by_kdem = false;
  bool oversubscribed = false;
  std::vector<std::string> kokkos_args;
  std::string line;
};

ThreadChoice choose_threads(const ThreadRequest& req);

}  // namespace kdem
