add_library(kdem_core
  binning.cpp
  comm.cpp
  decomposition.cpp
  grain_buffer.cpp
  grain_extent.cpp
  particles.cpp
  domain.cpp
  neighbor_list.cpp
  pair_state.cpp
  integrator.cpp
  simulation.cpp
)
add_library(kdem::core ALIAS kdem_core)
target_include_directories(kdem_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:include/kdem>)
target_compile_features(kdem_core PUBLIC cxx_std_17)
target_link_libraries(kdem_core PUBLIC Kokkos::kokkos)
# kdem never reads errno: without it every sqrt is a bare sqrtsd instead of a compare and a
# branch to libm per call (docs/performance.md). Results are unchanged (sqrt is exact-rounded).
# kdem never tests or traps floating-point exceptions either: -fno-trapping-math lets GCC
# if-convert the contact laws' branches (both sides computed, one selected), which the SIMD
# contact pass of contact/pair_stage.hpp needs. Neither flag changes a computed value (they
# are not -ffast-math: no reassociation, IEEE results). -ffp-contract=off states the "no
# contraction" that GCC's -std=c++17 already implies and Clang's default does not: with FMA in
# the target (-march=native, aarch64) a compiler could fuse the vectorised and the row kernel's
# a*b+c differently, and their bit-identity (test_pair_block_kernel) would be lost.
target_compile_options(kdem_core PUBLIC
  $<$<AND:$<COMPILE_LANGUAGE:CXX>,$<CXX_COMPILER_ID:GNU,Clang>>:-fno-math-errno -fno-trapping-math -ffp-contract=off>)
# The same for device code: nvcc fuses a*b+c into an FMA by default (--fmad=true), which the host
# flag above does not reach, and it may fuse two inlined copies of one expression differently.
# kdem's bit-for-bit claims on the device rest on every copy rounding alike (the membrane's reused
# and searched cells, restarts), so a CUDA build turns contraction off there too (nvcc_wrapper
# passes --fmad to nvcc; every kdem target goes through it).
if("CUDA" IN_LIST Kokkos_DEVICES)
  target_compile_options(kdem_core PUBLIC $<$<COMPILE_LANGUAGE:CXX>:--fmad=false>)
endif()
if(KDEM_ENABLE_MPI)
  target_link_libraries(kdem_core PUBLIC MPI::MPI_CXX)
endif()
