# Unit tests (label "unit"). Append one call per test program, e.g.
#   kdem_add_test(test_neighbor_list SOURCES test_neighbor_list.cpp)
#   kdem_add_test(test_scatter_race SOURCES test_scatter_race.cpp THREADS 2 LABELS threads)
# See tests/CMakeLists.txt for all options.
kdem_add_test(test_math_shim SOURCES test_math_shim.cpp)
kdem_add_test(test_neighbor_list SOURCES test_neighbor_list.cpp)
kdem_add_test(test_pipeline SOURCES test_pipeline.cpp THREADS 2 LABELS threads)
kdem_add_test(test_contact_laws SOURCES test_contact_laws.cpp LABELS contact)
