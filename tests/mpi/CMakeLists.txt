# MPI tests (label "mpi"): one program run under mpiexec at several rank counts, e.g.
#   kdem_add_test(test_ranks_agree SOURCES test_ranks_agree.cpp MPI_RANKS 1 2 4)
# See tests/CMakeLists.txt for all options.
kdem_add_test(test_ranks_agree SOURCES test_ranks_agree.cpp MPI_RANKS 1 2 4 TIMEOUT 600)
kdem_add_test(test_bond_ranks SOURCES test_bond_ranks.cpp MPI_RANKS 1 2 4 LABELS bond TIMEOUT 600)
# Grains exactly on sub-domain faces and the periodic seam.
kdem_add_test(test_subdomain_boundaries SOURCES test_subdomain_boundaries.cpp MPI_RANKS 1 2 4 LABELS stability TIMEOUT 300)
# The membrane on 1, 2, 4 ranks: agrees with the one-rank run because migration keeps
# contact history for pairs that straddle ranks after a move (core/pair_state.cpp).
kdem_add_test(test_membrane_ranks SOURCES test_membrane_ranks.cpp MPI_RANKS 1 2 4 LABELS membrane TIMEOUT 300)
# Checkpoints across rank counts: np2 writes, np1 and np4 restart from it.
kdem_add_test(test_checkpoint_ranks SOURCES test_checkpoint_ranks.cpp MPI_RANKS 2 1 4 LABELS io checkpoint TIMEOUT 300)
if(TARGET test_checkpoint_ranks AND KDEM_ENABLE_MPI)
  target_compile_definitions(test_checkpoint_ranks PRIVATE
    "KDEM_CHECKPOINT_DIR=\"${CMAKE_CURRENT_BINARY_DIR}/checkpoint_ranks\"")
  set_tests_properties(test_checkpoint_ranks_np2 PROPERTIES FIXTURES_SETUP kdem_checkpoint_np2)
  set_tests_properties(test_checkpoint_ranks_np1 test_checkpoint_ranks_np4
                       PROPERTIES FIXTURES_REQUIRED kdem_checkpoint_np2)
endif()
# VTK under MPI: .pvtp of grains and bonds read back whole on 1, 2, 4 ranks.
if(KDEM_ENABLE_VTK)
  kdem_add_test(test_vtk_ranks SOURCES test_vtk_ranks.cpp MPI_RANKS 1 2 4 LABELS io vtk bond TIMEOUT 300
                LIBS VTK::IOXML VTK::CommonDataModel)
  if(TARGET test_vtk_ranks)  # output folders shared by the ranks, per build tree (not TMPDIR)
    target_compile_definitions(test_vtk_ranks PRIVATE "KDEM_TEST_BINARY_DIR=\"${CMAKE_CURRENT_BINARY_DIR}\"")
  endif()
endif()
# The kdem executable under mpiexec on 1, 2 and 4 ranks (tests/mpi/kdem_ranks.py): dense periodic,
# walled box with servos, bonded sample, radius expansion ([[phase]] grow) (thermo.csv to 1e-10, counts identical), restart written
# on 2 ranks read on 1 and 4, exit status and messages of errors under MPI, signals.csv of
# receivers on a driven chain (agreement, restart on other rank counts).
find_package(Python3 COMPONENTS Interpreter)
if(KDEM_ENABLE_MPI AND Python3_FOUND AND TARGET kdem)
  set(_cases dense walls bonded grow errors)
  if(KDEM_ENABLE_HDF5)
    list(APPEND _cases restart signals)  # checkpoints need HDF5
  endif()
  foreach(_case IN LISTS _cases)
    add_test(NAME kdem_ranks_${_case}
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/kdem_ranks.py --kdem $<TARGET_FILE:kdem>
              --mpiexec ${MPIEXEC_EXECUTABLE} --work ${CMAKE_CURRENT_BINARY_DIR}/kdem_ranks ${_case})
    set_tests_properties(kdem_ranks_${_case} PROPERTIES LABELS "mpi;cli" PROCESSORS 2 TIMEOUT 300
                         PASS_REGULAR_EXPRESSION "PASS" FAIL_REGULAR_EXPRESSION "FAIL:")
  endforeach()
  set_tests_properties(kdem_ranks_errors PROPERTIES LABELS "mpi;cli;stability")
endif()
# Per-contact output and per-grain stress on 1 and 2 ranks against the one-rank reference.
kdem_add_test(test_contact_ranks SOURCES test_contact_ranks.cpp MPI_RANKS 1 2 LABELS io contacts TIMEOUT 300)
if(TARGET test_contact_ranks)  # the series folder shared by the ranks, per build tree
  target_compile_definitions(test_contact_ranks PRIVATE "KDEM_TEST_BINARY_DIR=\"${CMAKE_CURRENT_BINARY_DIR}\"")
  kdem_test_uses_hdf5(test_contact_ranks)
endif()
# What a step costs the host on 1 and 2 ranks (allocations, copies).
kdem_add_test(test_step_budget_ranks SOURCES test_step_budget_ranks.cpp MPI_RANKS 1 2 TIMEOUT 120)
