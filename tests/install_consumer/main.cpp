// Uses installed kdem headers (core/..., core/kdem_config.hpp, core/kdem_git_hash.hpp) and a compiled library symbol.
#include <Kokkos_Core.hpp>

#include <cstdio>

#include "core/kdem_config.hpp"
#include "core/kdem_git_hash.hpp"
#include "core/particles.hpp"
#include "core/vec3.hpp"

int main(int argc, char* argv[]) {
  int rc = 0;
  Kokkos::initialize(argc, argv);
  {
    kdem::Particles p;
    p.reserve(100);  // defined in libkdem_core
    const kdem::Vec3 c = kdem::cross(kdem::Vec3(1, 0, 0), kdem::Vec3(0, 1, 0));
    if (p.capacity() < 100 || p.memory_bytes() == 0 || c.z != 1.0) rc = 1;
    std::printf("kdem %s (%s): capacity %d, %zu bytes, mpi %d hdf5 %d vtk %d -> %s\n", KDEM_VERSION, KDEM_GIT_HASH,
                p.capacity(), p.memory_bytes(), KDEM_HAVE_MPI, KDEM_HAVE_HDF5, KDEM_HAVE_VTK,
                rc == 0 ? "ok" : "FAILED");
  }
  Kokkos::finalize();
  return rc;
}
