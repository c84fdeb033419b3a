#include "drivers/thread_choice.hpp"

#include <Kokkos_Core.hpp>

#include <algorithm>
#include <cstdlib>
#include <sstream>

namespace kdem {
namespace {

// The leading positive integer of `s` (OMP_NUM_THREADS may be a list "4,2"), else 0.
long leading_count(const std::string& s) {
  char* end = nullptr;
  const long n = std::strtol(s.c_str(), &end, 10);
  return end != s.c_str() && n > 0 ? n : 0;
}

// The count of a --kokkos-threads=N / --kokkos-num-threads=N argument, else 0.
long kokkos_arg_count(const std::string& a) {
  for (const char* key : {"--kokkos-threads=", "--kokkos-num-threads="}) {
    const std::string k(key);
    if (a.compare(0, k.size(), k) == 0) return leading_count(a.substr(k.size()));
  }
  return 0;
}

std::string plural(long n, const char* one, const char* many) {
  return std::to_string(n) + " " + (n == 1 ? one : many);
}

}  // namespace

ThreadChoice choose_threads(const ThreadRequest& req) {
  ThreadChoice c;
  c.kokkos_args = req.kokkos_args;
  const long cores = req.cores;
  const int node_ranks = std::max(1, req.node_ranks);
  long asked = req.cli_threads;
  bool asked_somehow = req.cli_threads > 0;
  for (const auto& a : req.kokkos_args) {
    if (a.find("threads") == std::string::npos) continue;
    asked_somehow = true;
    if (const long n = kokkos_arg_count(a)) asked = asked > 0 ? asked : n;
  }
  if (req.omp_num_threads) {
    asked_somehow = true;
    if (asked == 0) asked = leading_count(req.omp_num_threads);
  }
  long threads = asked;
  if (!asked_somehow && cores > 0) {
    const long share = std::max(1L, cores / node_ranks);
    const long by_size = std::max(1L, req.grains / std::max(1, req.ranks) / 1000);
    threads = std::min(share, by_size);
    c.chosen_by_kdem = true;
  }
  if (threads <= 0) threads = cores > 0 ? cores : 1;  // asked without a number: OpenMP's default
  c.threads = static_cast<int>(threads);
  if (req.cli_threads > 0 || c.chosen_by_kdem) {
#if KOKKOS_VERSION >= 40000
    c.kokkos_args.push_back("--kokkos-num-threads=" + std::to_string(c.threads));
#else
    c.kokkos_args.push_back("--kokkos-threads=" + std::to_string(c.threads));
#endif
  }
  c.oversubscribed = cores > 0 && static_cast<long>(node_ranks) * threads > cores;
  if (!req.root || c.oversubscribed) c.kokkos_args.push_back("--kokkos-disable-warnings");

  if (req.ranks > 1 || c.oversubscribed) {
    std::ostringstream s;
    s << "kdem: " << plural(threads, "thread", "threads") << " per rank";
    if (req.ranks > 1) s << ", " << plural(node_ranks, "rank", "ranks") << " on this node";
    s << ", " << (cores > 0 ? plural(cores, "core", "cores") : std::string("cores unknown"));
    if (c.chosen_by_kdem)
      s << " (chosen: the node's cores shared by its ranks, at most one thread per 1000 grains of a rank)";
    else
      s << " (as asked)";
    if (c.oversubscribed)
      s << "; oversubscribed: " << node_ranks * threads << " threads on " << cores
        << (c.chosen_by_kdem ? " cores, each rank needs one" : " cores") << ", expect it to run slower";
    c.line = s.str();
  }
  return c;
}

}  // namespace kdem
