# Stability and robustness tests (label "stability"); see docs/errors.md.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_FOUND AND TARGET kdem)
  # Every malformed input in bad_inputs/cases.txt: exit code and exact message; docs/errors.md
  # must be what the same list generates.
  add_test(NAME stability:bad_inputs
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/run_bad_inputs.py
            --kdem $<TARGET_FILE:kdem> --check-doc ${PROJECT_SOURCE_DIR}/docs/errors.md)
  set_tests_properties(stability:bad_inputs PROPERTIES LABELS "stability" TIMEOUT 300
    ENVIRONMENT "OMP_NUM_THREADS=1")
endif()
