# MPI tests (label "mpi"): one program run under mpiexec at several rank counts, e.g.
#   kdem_add_test(test_ranks_agree SOURCES test_ranks_agree.cpp MPI_RANKS 1 2 4)
# See tests/CMakeLists.txt for all options.
kdem_add_test(test_ranks_agree SOURCES test_ranks_agree.cpp MPI_RANKS 1 2 4 TIMEOUT 600)
kdem_add_test(test_bond_ranks SOURCES test_bond_ranks.cpp MPI_RANKS 1 2 4 LABELS bond TIMEOUT 600)
