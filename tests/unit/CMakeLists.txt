# Unit tests (label "unit"). Append one call per test program, e.g.
#   kdem_add_test(test_neighbor_list SOURCES test_neighbor_list.cpp)
#   kdem_add_test(test_scatter_race SOURCES test_scatter_race.cpp THREADS 2 LABELS threads)
# See tests/CMakeLists.txt for all options.
kdem_add_test(test_math_shim SOURCES test_math_shim.cpp)
kdem_add_test(test_neighbor_list SOURCES test_neighbor_list.cpp)
kdem_add_test(test_pipeline SOURCES test_pipeline.cpp THREADS 2 LABELS threads)
kdem_add_test(test_contact_laws SOURCES test_contact_laws.cpp LABELS contact)
# io/ and the kdem command (io/driver helper)
kdem_add_test(test_scene_reader SOURCES test_scene_reader.cpp LABELS io)
kdem_add_test(test_grain_sources SOURCES test_grain_sources.cpp LABELS io)
kdem_add_test(test_io_writers SOURCES test_io_writers.cpp LABELS io)
kdem_add_test(test_kdem_cli SOURCES test_kdem_cli.cpp LABELS io cli)
target_compile_definitions(test_kdem_cli PRIVATE "KDEM_EXE=\"$<TARGET_FILE:kdem>\""
                                                  "KDEM_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")
add_dependencies(test_kdem_cli kdem)
kdem_add_test(test_wall_expression SOURCES test_wall_expression.cpp LABELS walls)
kdem_add_test(test_guard SOURCES test_guard.cpp)
