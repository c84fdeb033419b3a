// STREAM-like triad a(i) = b(i) + s c(i) through Kokkos (the same backend and threads as kdem):
// the memory bandwidth that the roofline estimate in docs/performance.md divides by.
// usage: kdem_stream_triad [--n ELEMENTS] [--repeat R]   (threads: OMP_NUM_THREADS / --kokkos-threads)
// Prints one JSON line: best and median GB/s over R repetitions, counting 3 x 8 bytes per element
// (STREAM's convention: the write-allocate read of a is not counted).
#include <Kokkos_Core.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  Kokkos::initialize(argc, argv);
  int rc = 0;
  {
    long n = 20000000;
    int repeat = 10;
    for (int a = 1; a < argc; ++a) {
      const std::string k = argv[a];
      if (k == "--n" && a + 1 < argc)
        n = std::atol(argv[++a]);
      else if (k == "--repeat" && a + 1 < argc)
        repeat = std::max(1, std::atoi(argv[++a]));
      else if (k.rfind("--kokkos", 0) == 0)
        continue;
      else {
        std::fprintf(stderr, "usage: kdem_stream_triad [--n ELEMENTS] [--repeat R]\n");
        rc = 2;
      }
    }
    if (rc == 0) {
      using V = Kokkos::View<double*>;
      V a("a", n), b("b", n), c("c", n);
      Kokkos::parallel_for(
          "kdem::perf::stream_init", n, KOKKOS_LAMBDA(const long i) {
            b(i) = 1.0 + 1e-9 * i;
            c(i) = 2.0;
          });
      Kokkos::fence();
      const double s = 3.0;
      std::vector<double> gbs;
      for (int r = 0; r < repeat + 1; ++r) {
        Kokkos::Timer t;
        Kokkos::parallel_for(
            "kdem::perf::stream_triad", n, KOKKOS_LAMBDA(const long i) { a(i) = b(i) + s * c(i); });
        Kokkos::fence();
        const double sec = t.seconds();
        if (r > 0) gbs.push_back(3.0 * 8.0 * n / sec / 1e9);  // the first pass faults the pages in
      }
      double check = 0;
      Kokkos::parallel_reduce(
          "kdem::perf::stream_check", n, KOKKOS_LAMBDA(const long i, double& acc) { acc += a(i); }, check);
      std::sort(gbs.begin(), gbs.end());
      std::printf(
          "{\"benchmark\":\"kdem_stream_triad\",\"elements\":%ld,\"bytes_per_element\":24,\"threads\":%d,"
          "\"repeat\":%d,\"best_GB_per_s\":%.3f,\"median_GB_per_s\":%.3f,\"checksum\":%.6e}\n",
          n, Kokkos::DefaultExecutionSpace().concurrency(), repeat, gbs.back(), gbs[gbs.size() / 2], check);
    }
  }
  Kokkos::finalize();
  return rc;
}
