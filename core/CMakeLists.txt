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
# are not -ffast-math: no reassociation, no contraction, IEEE results).
target_compile_options(kdem_core PUBLIC
  $<$<AND:$<COMPILE_LANGUAGE:CXX>,$<CXX_COMPILER_ID:GNU,Clang>>:-fno-math-errno -fno-trapping-math>)
if(KDEM_ENABLE_MPI)
  target_link_libraries(kdem_core PUBLIC MPI::MPI_CXX)
endif()
