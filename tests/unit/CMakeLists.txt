# Unit tests (label "unit"). Append one call per test program, e.g.
#   kdem_add_test(test_neighbor_list SOURCES test_neighbor_list.cpp)
#   kdem_add_test(test_scatter_race SOURCES test_scatter_race.cpp THREADS 2 LABELS threads)
# See tests/CMakeLists.txt for all options.
kdem_add_test(test_math_shim SOURCES test_math_shim.cpp)
kdem_add_test(test_neighbor_list SOURCES test_neighbor_list.cpp)
kdem_add_test(test_binning SOURCES test_binning.cpp)
kdem_add_test(test_pipeline SOURCES test_pipeline.cpp THREADS 2 LABELS threads)
kdem_add_test(test_contact_laws SOURCES test_contact_laws.cpp LABELS contact)
kdem_add_test(test_pair_block_kernel SOURCES test_pair_block_kernel.cpp LABELS contact)
# io/ and the kdem command
kdem_add_test(test_scene_reader SOURCES test_scene_reader.cpp LABELS io)
kdem_add_test(test_grain_sources SOURCES test_grain_sources.cpp LABELS io)
kdem_add_test(test_size_distribution SOURCES test_size_distribution.cpp LABELS io)
kdem_add_test(test_io_writers SOURCES test_io_writers.cpp LABELS io)
kdem_add_test(test_kdem_cli SOURCES test_kdem_cli.cpp LABELS io cli)
target_compile_definitions(test_kdem_cli PRIVATE "KDEM_EXE=\"$<TARGET_FILE:kdem>\""
                                                  "KDEM_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")
add_dependencies(test_kdem_cli kdem)
kdem_add_test(test_wall_expression SOURCES test_wall_expression.cpp LABELS walls)
kdem_add_test(test_wall_scene SOURCES test_wall_scene.cpp LABELS walls io cli)
target_compile_definitions(test_wall_scene PRIVATE "KDEM_EXE=\"$<TARGET_FILE:kdem>\"" "KDEM_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")
add_dependencies(test_wall_scene kdem)
kdem_add_test(test_scene_variables SOURCES test_scene_variables.cpp LABELS variables io)
# nvcc's front end (cudafe++) does not finish this file (over 20 minutes at 100 % CPU, where every
# other test compiles in under 30 s); it drives the kdem binary and has no device code, so the CUDA
# build leaves it out and the CPU builds run it.
if(NOT "CUDA" IN_LIST Kokkos_DEVICES)
  kdem_add_test(test_user_columns SOURCES test_user_columns.cpp LABELS variables io cli)
  target_compile_definitions(test_user_columns PRIVATE "KDEM_EXE=\"$<TARGET_FILE:kdem>\"" "KDEM_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")
  add_dependencies(test_user_columns kdem)
endif()
kdem_add_test(test_guard SOURCES test_guard.cpp)
kdem_add_test(test_stress_invariants SOURCES test_stress_invariants.cpp LABELS stress)
# The kdem driver's thread choice per rank (compiled from drivers/).
kdem_add_test(test_thread_choice SOURCES test_thread_choice.cpp ${PROJECT_SOURCE_DIR}/drivers/thread_choice.cpp LABELS cli)
# Checkpoints, time series, VTK, plots
kdem_add_test(test_checkpoint SOURCES test_checkpoint.cpp LABELS io checkpoint TIMEOUT 600)
# HDF5 grain files ([grains] file = "*.h5"); the test writes its files with io/hdf5_io.hpp.
if(KDEM_ENABLE_HDF5)
  if(TARGET hdf5::hdf5)
    kdem_add_test(test_grain_hdf5 SOURCES test_grain_hdf5.cpp LABELS io LIBS hdf5::hdf5)
  else()
    kdem_add_test(test_grain_hdf5 SOURCES test_grain_hdf5.cpp LABELS io LIBS ${HDF5_C_LIBRARIES} ${HDF5_LIBRARIES})
    target_include_directories(test_grain_hdf5 PRIVATE ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
    target_compile_definitions(test_grain_hdf5 PRIVATE ${HDF5_C_DEFINITIONS} ${HDF5_DEFINITIONS})
  endif()
else()
  kdem_add_test(test_grain_hdf5 SOURCES test_grain_hdf5.cpp LABELS io)
endif()
# Fault injection through the kdem binary (label faults): file size limits, folder locks,
# refused and continued restarts, crafted inputs, kill -9 / restart loops
# (KDEM_KILL_TRIALS trials, default 10; `ctest -L long` runs 50).
if(KDEM_ENABLE_HDF5 AND TARGET hdf5::hdf5)
  set(_faults_libs LIBS hdf5::hdf5)
elseif(KDEM_ENABLE_HDF5)
  set(_faults_libs LIBS ${HDF5_C_LIBRARIES} ${HDF5_LIBRARIES})
else()
  set(_faults_libs "")
endif()
kdem_add_test(test_kdem_faults SOURCES test_kdem_faults.cpp LABELS faults io cli TIMEOUT 600 ${_faults_libs})
if(KDEM_ENABLE_HDF5 AND NOT TARGET hdf5::hdf5)
  target_include_directories(test_kdem_faults PRIVATE ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
  target_compile_definitions(test_kdem_faults PRIVATE ${HDF5_C_DEFINITIONS} ${HDF5_DEFINITIONS})
endif()
target_compile_definitions(test_kdem_faults PRIVATE "KDEM_EXE=\"$<TARGET_FILE:kdem>\"")
add_dependencies(test_kdem_faults kdem)
kdem_add_test(test_kdem_restart SOURCES test_kdem_restart.cpp LABELS io checkpoint cli TIMEOUT 600)
target_compile_definitions(test_kdem_restart PRIVATE "KDEM_EXE=\"$<TARGET_FILE:kdem>\"" "KDEM_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")
add_dependencies(test_kdem_restart kdem)
# [[phase]] grow (radius expansion) end to end: closed-form lattice, mean stress target, restart.
kdem_add_test(test_grain_growth SOURCES test_grain_growth.cpp LABELS io phase TIMEOUT 600)
target_compile_definitions(test_grain_growth PRIVATE "KDEM_EXE=\"$<TARGET_FILE:kdem>\"")
add_dependencies(test_grain_growth kdem)
if(KDEM_ENABLE_VTK)
  kdem_add_test(test_vtk_output SOURCES test_vtk_output.cpp LABELS io vtk LIBS VTK::IOXML VTK::CommonDataModel)
endif()
# Python with h5py and matplotlib: Debian's python3 (a pyenv/venv python3 first on PATH may lack
# them). Tests that need it are skipped (not added) when there is none.
find_program(KDEM_PATH_PYTHON3 python3)
set(KDEM_TEST_PYTHON3 "")
foreach(_py IN ITEMS /usr/bin/python3 ${KDEM_PATH_PYTHON3})
  if(NOT KDEM_TEST_PYTHON3 AND EXISTS "${_py}")
    execute_process(COMMAND "${_py}" -c "import h5py, matplotlib" RESULT_VARIABLE _rc OUTPUT_QUIET ERROR_QUIET)
    if(_rc EQUAL 0)
      set(KDEM_TEST_PYTHON3 "${_py}")
    endif()
  endif()
endforeach()
target_compile_definitions(test_checkpoint PRIVATE "KDEM_PYTHON3=\"${KDEM_TEST_PYTHON3}\"")
target_compile_definitions(test_kdem_restart PRIVATE "KDEM_PYTHON3=\"${KDEM_TEST_PYTHON3}\"")
# Tests that need only the standard library run with either python3.
set(KDEM_ANY_PYTHON3 "${KDEM_TEST_PYTHON3}")
if(NOT KDEM_ANY_PYTHON3)
  set(KDEM_ANY_PYTHON3 "${KDEM_PATH_PYTHON3}")
endif()
if(KDEM_ANY_PYTHON3)
  # The progress and phase lines on a pseudo-terminal and on a pipe, and the final summary.
  add_test(NAME "progress_output" COMMAND "${KDEM_ANY_PYTHON3}" "${CMAKE_CURRENT_SOURCE_DIR}/test_progress_output.py"
           "$<TARGET_FILE:kdem>" "${CMAKE_CURRENT_BINARY_DIR}/progress_output")
  set_tests_properties("progress_output" PROPERTIES LABELS "unit;io;cli;python" TIMEOUT 300)
  # The series plot.py and plot_walls.py draw (no matplotlib needed), and their start-up.
  add_test(NAME "plot_series" COMMAND "${KDEM_ANY_PYTHON3}" "${CMAKE_CURRENT_SOURCE_DIR}/test_plot_series.py"
           "${PROJECT_SOURCE_DIR}/scripts" "${CMAKE_CURRENT_BINARY_DIR}/plot_series")
  set_tests_properties("plot_series" PROPERTIES LABELS "unit;io;python" TIMEOUT 120)
endif()
if(KDEM_TEST_PYTHON3)
  add_test(NAME "plot_script" COMMAND "${KDEM_TEST_PYTHON3}" "${CMAKE_CURRENT_SOURCE_DIR}/test_plot_script.py"
           "${PROJECT_SOURCE_DIR}/scripts/plot.py" "${CMAKE_CURRENT_BINARY_DIR}/plot_script")
  set_tests_properties("plot_script" PROPERTIES LABELS "unit;io;python" TIMEOUT 120)
  # scripts/plot_lab.py on the thermo.csv of a small compression run.
  add_test(NAME "plot_lab" COMMAND "${KDEM_TEST_PYTHON3}" "${CMAKE_CURRENT_SOURCE_DIR}/test_plot_lab.py"
           "$<TARGET_FILE:kdem>" "${PROJECT_SOURCE_DIR}/scripts/plot_lab.py" "${CMAKE_CURRENT_BINARY_DIR}/plot_lab")
  set_tests_properties("plot_lab" PROPERTIES LABELS "unit;io;python" TIMEOUT 120 PASS_REGULAR_EXPRESSION "PASS")
  # scripts/wave_analysis.py on the signals.csv of scenes/verification/wave_chain.toml.
  add_test(NAME "wave_analysis" COMMAND "${KDEM_TEST_PYTHON3}" "${CMAKE_CURRENT_SOURCE_DIR}/test_wave_analysis.py"
           "$<TARGET_FILE:kdem>" "${PROJECT_SOURCE_DIR}/scripts/wave_analysis.py"
           "${PROJECT_SOURCE_DIR}/scenes/verification/wave_chain.toml" "${CMAKE_CURRENT_BINARY_DIR}/wave_analysis")
  set_tests_properties("wave_analysis" PROPERTIES LABELS "unit;io;python;waves" TIMEOUT 120 PASS_REGULAR_EXPRESSION "PASS")
  # perf/plot_wave_convergence.py on the stored sweep (docs/waves.md "Error against run time").
  add_test(NAME "plot_wave_convergence" COMMAND "${KDEM_TEST_PYTHON3}"
           "${CMAKE_CURRENT_SOURCE_DIR}/test_plot_wave_convergence.py" "${PROJECT_SOURCE_DIR}/perf/plot_wave_convergence.py"
           "${PROJECT_SOURCE_DIR}/docs/perf/wave_convergence_sc_lattice.json" "${CMAKE_CURRENT_BINARY_DIR}/plot_wave_convergence")
  set_tests_properties("plot_wave_convergence" PROPERTIES LABELS "unit;python;waves" TIMEOUT 120 PASS_REGULAR_EXPRESSION "PASS")
  # Shear and compression waves of a simple-cubic Hertz-Mindlin lattice at 100 kPa against the
  # effective-medium speeds (docs/waves.md), measured with scripts/wave_analysis.py.
  add_test(NAME "sc_lattice_waves" COMMAND "${KDEM_TEST_PYTHON3}"
           "${PROJECT_SOURCE_DIR}/tests/verification/test_sc_lattice_waves.py" "$<TARGET_FILE:kdem>"
           "${PROJECT_SOURCE_DIR}/scripts/wave_analysis.py" "${CMAKE_CURRENT_BINARY_DIR}/sc_lattice_waves")
  set_tests_properties("sc_lattice_waves" PROPERTIES LABELS "verification;waves;python" TIMEOUT 300
                       PASS_REGULAR_EXPRESSION "PASS")
  if(KDEM_ENABLE_HDF5)
    add_test(NAME "series_h5py_example" COMMAND "${KDEM_TEST_PYTHON3}"
             "${CMAKE_CURRENT_SOURCE_DIR}/test_series_example.py" "$<TARGET_FILE:kdem>"
             "${PROJECT_SOURCE_DIR}/docs/output.md" "${CMAKE_CURRENT_BINARY_DIR}/series_example")
    set_tests_properties("series_h5py_example" PROPERTIES LABELS "unit;io;python" TIMEOUT 120
                         ENVIRONMENT "OMP_NUM_THREADS=1")
  endif()
else()
  message(STATUS "tests: no python3 with h5py and matplotlib; plot_script and series_h5py_example not added")
endif()
