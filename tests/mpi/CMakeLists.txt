# MPI tests (label "mpi"): one program run under mpiexec at several rank counts, e.g.
#   kdem_add_test(test_ranks_agree SOURCES test_ranks_agree.cpp MPI_RANKS 1 2 4)
# See tests/CMakeLists.txt for all options.
kdem_add_test(test_ranks_agree SOURCES test_ranks_agree.cpp MPI_RANKS 1 2 4 TIMEOUT 600)
kdem_add_test(test_bond_ranks SOURCES test_bond_ranks.cpp MPI_RANKS 1 2 4 LABELS bond TIMEOUT 600)
# Checkpoints across rank counts (data-I/O engineer): np2 writes, np1 and np4 restart from it.
kdem_add_test(test_checkpoint_ranks SOURCES test_checkpoint_ranks.cpp MPI_RANKS 2 1 4 LABELS io checkpoint TIMEOUT 300)
if(TARGET test_checkpoint_ranks AND KDEM_ENABLE_MPI)
  target_compile_definitions(test_checkpoint_ranks PRIVATE
    "KDEM_CHECKPOINT_DIR=\"${CMAKE_CURRENT_BINARY_DIR}/checkpoint_ranks\"")
  set_tests_properties(test_checkpoint_ranks_np2 PROPERTIES FIXTURES_SETUP kdem_checkpoint_np2)
  set_tests_properties(test_checkpoint_ranks_np1 test_checkpoint_ranks_np4
                       PROPERTIES FIXTURES_REQUIRED kdem_checkpoint_np2)
endif()
# VTK under MPI (data-I/O engineer): .pvtp of grains and bonds read back whole on 1, 2, 4 ranks.
if(KDEM_ENABLE_VTK)
  kdem_add_test(test_vtk_ranks SOURCES test_vtk_ranks.cpp MPI_RANKS 1 2 4 LABELS io vtk bond TIMEOUT 300
                LIBS VTK::IOXML VTK::CommonDataModel)
endif()
