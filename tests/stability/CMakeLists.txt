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

# Extreme cases through the kdem binary (run_extreme.py CASE): stiff/soft grains at 0.5, 0.9,
# 1.0 and 1.5 x the critical step, impacts up to 100 m/s (overlap limit), friction 0 and 10,
# restitution ~0 and 1, energy drift of an undamped elastic system: two grains bouncing
# (energy_*) and 27 grains with many contacts, audited (gas_*): 20k steps; 10^6 steps: label long.
# The 10^6-step runs (~1 and ~3 min) are registered only with -DKDEM_LONG_TESTS=ON (scripts/test.sh
# runs every registered test); run them with: ctest -L long.
if(Python3_FOUND AND TARGET kdem)
  set(_cases stiff soft hooke_dt_one impact_100 impact_speeds friction restitution energy_short gas_short)
  if(KDEM_LONG_TESTS)
    list(APPEND _cases energy_long gas_long)
  endif()
  foreach(_case IN LISTS _cases)
    add_test(NAME stability:extreme:${_case}
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/run_extreme.py --kdem $<TARGET_FILE:kdem> ${_case})
    set(_labels stability)
    set(_timeout 120)
    if(_case MATCHES "_long$")
      set(_labels long)
      set(_timeout 1800)
    endif()
    set_tests_properties(stability:extreme:${_case} PROPERTIES LABELS "${_labels}" TIMEOUT ${_timeout}
      ENVIRONMENT "OMP_NUM_THREADS=1")
  endforeach()
endif()

# Fuzz targets (scripts/fuzz.sh builds them with clang and -fsanitize=fuzzer: KDEM_FUZZ=ON).
# Without KDEM_FUZZ the same sources are linked with replay_main.cpp and ctest runs every saved
# input of fuzz_regressions/ (plus the bad-input scenes and grain files as seeds).
option(KDEM_FUZZ "build the libFuzzer targets (clang)" OFF)
foreach(_target scene grain_csv)
  if(KDEM_FUZZ)
    add_executable(kdem_fuzz_${_target} fuzz/fuzz_${_target}.cpp)
    target_compile_options(kdem_fuzz_${_target} PRIVATE -fsanitize=fuzzer)
    target_link_options(kdem_fuzz_${_target} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(kdem_fuzz_${_target} fuzz/fuzz_${_target}.cpp fuzz/replay_main.cpp)
  endif()
  target_link_libraries(kdem_fuzz_${_target} PRIVATE kdem::kdem)
  add_test(NAME stability:fuzz_regressions:${_target}
    COMMAND kdem_fuzz_${_target} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_regressions/${_target}
            ${CMAKE_CURRENT_SOURCE_DIR}/bad_inputs)
  set_tests_properties(stability:fuzz_regressions:${_target} PROPERTIES LABELS "stability" TIMEOUT 120)
endforeach()

# The same saved inputs through the kdem binary: `kdem check` exits 2 with one error message.
if(Python3_FOUND AND TARGET kdem)
  add_test(NAME stability:fuzz_regressions:cli
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz_regressions.py --kdem $<TARGET_FILE:kdem>)
  set_tests_properties(stability:fuzz_regressions:cli PROPERTIES LABELS "stability" TIMEOUT 120
    ENVIRONMENT "OMP_NUM_THREADS=1")
endif()

# Binning at extreme size ratios and grains on bin boundaries (brute-force oracle).
kdem_add_test(test_binning_extremes SOURCES test_binning_extremes.cpp LABELS stability)
kdem_add_test(test_energy_audit SOURCES test_energy_audit.cpp LABELS stability)
kdem_add_test(test_extreme_cases SOURCES test_extreme_cases.cpp LABELS stability)
kdem_add_test(test_wall_limits SOURCES test_wall_limits.cpp LABELS stability walls)
