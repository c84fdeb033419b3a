# Example drivers (docs/api.md, "Example drivers"): small programs that use kdem as a library,
# built with the project and run (short) by the tests below (label examples). The folder is
# also a project of its own against an installed kdem (installed as share/doc/kdem/examples):
#   cmake -S <prefix>/share/doc/kdem/examples -B build -DCMAKE_PREFIX_PATH=<prefix>
if(NOT TARGET kdem::kdem)
  cmake_minimum_required(VERSION 3.16)
  project(kdem_examples LANGUAGES CXX)
  find_package(kdem 0.1 CONFIG REQUIRED)
endif()
foreach(_example IN ITEMS cyclic_loading stop_rule body_force_stage)
  add_executable(kdem_example_${_example} ${_example}.cpp)
  target_link_libraries(kdem_example_${_example} PRIVATE kdem::kdem)
endforeach()

if(BUILD_TESTING)
  set(_scene "${CMAKE_CURRENT_SOURCE_DIR}/scenes/cyclic_box.toml")
  set(_csv "${CMAKE_CURRENT_BINARY_DIR}/cyclic_loading.csv")
  # Three cycles of 0.2 % axial strain after the consolidation; check_cyclic_loading.py reads
  # the CSV: the measured strain follows the prescribed one, q rises and falls with it.
  add_test(NAME example.cyclic_loading
    COMMAND kdem_example_cyclic_loading "${_scene}" "${_csv}" 3 0.002 0.2)
  add_test(NAME example.cyclic_loading_check
    COMMAND python3 "${CMAKE_CURRENT_SOURCE_DIR}/check_cyclic_loading.py" "${_csv}")
  set_tests_properties(example.cyclic_loading_check PROPERTIES DEPENDS example.cyclic_loading)
  add_test(NAME example.stop_rule COMMAND kdem_example_stop_rule "${_scene}" 0.002 5)
  set_tests_properties(example.stop_rule PROPERTIES
    PASS_REGULAR_EXPRESSION "consolidated at step [0-9]+: mean_wall_stress 9[89][0-9.]+ Pa|consolidated at step [0-9]+: mean_wall_stress 10[01][0-9.]+ Pa")
  add_test(NAME example.body_force_stage COMMAND kdem_example_body_force_stage)
  set_tests_properties(example.cyclic_loading example.cyclic_loading_check example.stop_rule
                       example.body_force_stage PROPERTIES LABELS examples TIMEOUT 300
                       ENVIRONMENT "OMP_NUM_THREADS=1;OMP_PROC_BIND=false")
endif()
