// choose_threads (drivers/thread_choice.hpp): the thread count per rank, the Kokkos arguments
// and the one line rank 0 prints.
#include <catch2/catch_test_macros.hpp>

#include <algorithm>
#include <string>

#include "drivers/thread_choice.hpp"

using kdem::choose_threads;
using kdem::ThreadRequest;

namespace {

bool has(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

bool has_thread_arg(const std::vector<std::string>& v, int n) {
  return has(v, "--kokkos-threads=" + std::to_string(n)) || has(v, "--kokkos-num-threads=" + std::to_string(n));
}

ThreadRequest request(long grains, int ranks, long cores) {
  ThreadRequest r;
  r.grains = grains;
  r.ranks = ranks;
  r.node_ranks = ranks;
  r.cores = cores;
  return r;
}

}  // namespace

TEST_CASE("one rank: all cores for a large scene, one per 1000 grains for a small one") {
  auto c = choose_threads(request(100000, 1, 8));
  CHECK(c.threads == 8);
  CHECK(c.chosen_by_kdem);
  CHECK_FALSE(c.oversubscribed);
  CHECK(has_thread_arg(c.kokkos_args, 8));
  CHECK_FALSE(has(c.kokkos_args, "--kokkos-disable-warnings"));
  CHECK(c.line.empty());  // one rank, nothing to say
  c = choose_threads(request(2500, 1, 8));
  CHECK(c.threads == 2);
  c = choose_threads(request(10, 1, 8));
  CHECK(c.threads == 1);
}

TEST_CASE("ranks share the node's cores and never oversubscribe by kdem's own choice when they fit") {
  auto c = choose_threads(request(1000000, 4, 16));
  CHECK(c.threads == 4);
  CHECK_FALSE(c.oversubscribed);
  CHECK(c.line.find("4 threads per rank, 4 ranks on this node, 16 cores (chosen") == 6);
  CHECK(c.line.find("oversubscribed") == std::string::npos);
  // Rank 0 keeps Kokkos' warnings; the other ranks' would repeat them.
  CHECK_FALSE(has(c.kokkos_args, "--kokkos-disable-warnings"));
  auto r = request(1000000, 4, 16);
  r.root = false;
  CHECK(has(choose_threads(r).kokkos_args, "--kokkos-disable-warnings"));
}

TEST_CASE("more ranks than cores: one thread each, said once, Kokkos' per-rank warning off") {
  const auto c = choose_threads(request(1000000, 4, 2));
  CHECK(c.threads == 1);
  CHECK(c.oversubscribed);
  CHECK(has_thread_arg(c.kokkos_args, 1));
  CHECK(has(c.kokkos_args, "--kokkos-disable-warnings"));
  CHECK(c.line.find("oversubscribed: 4 threads on 2 cores") != std::string::npos);
  CHECK(c.line.find('\n') == std::string::npos);
}

TEST_CASE("a count the user asked for wins and is reported as asked") {
  auto r = request(1000000, 2, 2);
  r.cli_threads = 3;
  auto c = choose_threads(r);
  CHECK(c.threads == 3);
  CHECK_FALSE(c.chosen_by_kdem);
  CHECK(has_thread_arg(c.kokkos_args, 3));
  CHECK(c.oversubscribed);
  CHECK(c.line.find("(as asked); oversubscribed: 6 threads on 2 cores") != std::string::npos);

  r = request(1000000, 2, 8);
  r.omp_num_threads = "2,1";  // OpenMP reads it itself: no thread argument is added
  c = choose_threads(r);
  CHECK(c.threads == 2);
  CHECK_FALSE(has_thread_arg(c.kokkos_args, 2));
  CHECK_FALSE(c.oversubscribed);

  r = request(1000000, 1, 4);
  r.kokkos_args = {"--kokkos-threads=6"};
  c = choose_threads(r);
  CHECK(c.threads == 6);
  CHECK(c.kokkos_args.size() == 2);  // the user's argument and the warnings switch
  CHECK(c.oversubscribed);
  CHECK_FALSE(c.line.empty());  // one rank, but oversubscribed: said once
}
