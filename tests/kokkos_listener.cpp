// main() and a Catch2 event listener shared by every kdem test executable (tests/CMakeLists.txt
// links it through kdem_add_test).
//
// Kokkos is initialised by the listener when the test run starts and finalised when it ends,
// never at static-initialisation time and never for `--list-tests` / `--list-tags`: CTest's test
// discovery runs the executable with --list-tests at build time, and Kokkos start-up messages
// on stdout would otherwise end up in the list of test names.
//
// Command line: Kokkos' own options (--kokkos-...) are taken out before Catch2 sees them and
// handed to Kokkos::initialize, e.g.  ./test_foo "[tag]" --kokkos-num-threads=2
// (Kokkos 3.4 spells it --kokkos-threads=2; KOKKOS_NUM_THREADS / OMP_NUM_THREADS work on all).
// With KDEM_TEST_MPI the executable also initialises MPI (before Kokkos) and finalises it last.
#include <catch2/catch_session.hpp>
#include <catch2/reporters/catch_reporter_event_listener.hpp>
#include <catch2/reporters/catch_reporter_registrars.hpp>

#include <Kokkos_Core.hpp>

#include <cstdlib>
#include <cstring>
#include <vector>

#if KDEM_TEST_MPI
#include <mpi.h>
#endif

namespace {

// Kokkos' part of the command line (argv[0] first), filled by main() before the run.
std::vector<char*>& kokkos_args() {
  static std::vector<char*> args;
  return args;
}

bool g_kokkos_started_here = false;

class KokkosListener : public Catch::EventListenerBase {
 public:
  using Catch::EventListenerBase::EventListenerBase;

  void testRunStarting(Catch::TestRunInfo const&) override {
    if (Kokkos::is_initialized()) return;
    // Kokkos warns on stdout when OMP_PROC_BIND is unset. Thread binding was already decided
    // by the OpenMP runtime at load time, so this only silences the message: tests under
    // `ctest -j` run side by side and must not be pinned to the same cores.
    setenv("OMP_PROC_BIND", "false", 0);
    auto& args = kokkos_args();
    int argc = static_cast<int>(args.size());
    std::vector<char*> argv(args);
    argv.push_back(nullptr);
    Kokkos::initialize(argc, argv.data());
    g_kokkos_started_here = true;
  }

  void testRunEnded(Catch::TestRunStats const&) override {
    if (g_kokkos_started_here && Kokkos::is_initialized()) {
      Kokkos::finalize();
      g_kokkos_started_here = false;
    }
  }
};

}  // namespace

CATCH_REGISTER_LISTENER(KokkosListener)

int main(int argc, char* argv[]) {
#if KDEM_TEST_MPI
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
#endif
  // Split the command line: --kokkos-* to Kokkos, everything else to Catch2.
  std::vector<char*> catch_args;
  catch_args.push_back(argv[0]);
  kokkos_args().push_back(argv[0]);
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], "--kokkos-", 9) == 0) {
      kokkos_args().push_back(argv[i]);
    } else {
      catch_args.push_back(argv[i]);
    }
  }
  int rc = 0;
  {
    Catch::Session session;
    rc = session.applyCommandLine(static_cast<int>(catch_args.size()), catch_args.data());
    if (rc == 0) rc = session.run();
  }
  // A run that threw past testRunEnded still finalises Kokkos before MPI.
  if (g_kokkos_started_here && Kokkos::is_initialized()) Kokkos::finalize();
#if KDEM_TEST_MPI
  MPI_Finalize();
#endif
  return rc;
}
