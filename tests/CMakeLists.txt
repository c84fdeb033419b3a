# Catch2 v3 tests. Every test program is made with kdem_add_test (below); the folders append
# their calls to their own CMakeLists.txt:
#   tests/unit/          laws, geometry, lists, parsers      (label "unit" added automatically)
#   tests/verification/  closed forms and oracles             (label "verification")
#   tests/mpi/           the same scene on 1, 2 and 4 ranks   (label "mpi")
#
# kdem_add_test(<name> SOURCES a.cpp [b.cpp ...]
#               [LABELS l1 [l2 ...]]  extra ctest labels (select with ctest -L l1)
#               [LIBS lib ...]        more libraries (kdem::kdem is always linked)
#               [THREADS n]           OpenMP threads per test process (default 1, since ctest -j
#                                     runs tests side by side; use 2 for a race/concurrency test)
#               [MPI_RANKS n ...]     build with MPI and run the whole program under mpiexec once
#                                     per rank count (ctest names <name>_np<n>), e.g. MPI_RANKS 1 2 4
#               [TIMEOUT s])          per-test timeout in seconds (default 300)
#
# Each Catch2 TEST_CASE becomes its own ctest test, named "<name>:<test case name>", found by
# running the program with --list-tests at build time (catch_discover_tests); Kokkos is
# initialised by the listener in tests/kokkos_listener.cpp, which also provides main().
# A test program can also be run by hand: build/tests/unit/<name> [catch2 options] [--kokkos-...].
#
# GPU builds (a Kokkos with the CUDA device, e.g. scripts/setup.sh --cuda): Kokkos::initialize
# aborts where there is no GPU, so no test that starts Kokkos can run there. Every test then
# runs through the launcher kdem_device_run (device_run.cpp), gets the label "gpu" and
# SKIP_RETURN_CODE 4 (Catch2's skip code): without a device, ctest reports it "Skipped" (never
# "Passed"); on a GPU machine `ctest -L gpu` runs them all. This covers the add_test calls of
# every folder (add_test is wrapped below) as well as kdem_add_test; the few tests that start
# no Kokkos at all are listed in KDEM_TESTS_WITHOUT_DEVICE and run everywhere.
find_package(Catch2 3 CONFIG REQUIRED)
set_package_properties(Catch2 PROPERTIES TYPE REQUIRED PURPOSE "Unit and verification tests")
include(Catch)

# ---- GPU builds: the device launcher ---------------------------------------------------------
set(KDEM_DEVICE_TESTS OFF)
if("CUDA" IN_LIST Kokkos_DEVICES)
  set(KDEM_DEVICE_TESTS ON)
endif()
set(KDEM_TEST_LAUNCHER "")
set(KDEM_TESTS_WITHOUT_DEVICE plot_script plot_series)  # python only, no kdem program
if(KDEM_DEVICE_TESTS)
  if(CMAKE_VERSION VERSION_LESS 3.19)
    message(FATAL_ERROR "the tests of a GPU build need CMake 3.19 (cmake_language(DEFER))")
  endif()
  # Test discovery runs the programs at build time, where there may be no driver: a directory
  # with libcuda.so.1 -> the toolkit's stub (the library Kokkos links at build time).
  set(_stub_dir "${CMAKE_CURRENT_BINARY_DIR}/cuda-stub")
  set(_stub "")
  if(TARGET CUDA::cuda_driver)
    get_target_property(_stub CUDA::cuda_driver IMPORTED_LOCATION)
  endif()
  if(_stub AND _stub MATCHES "/stubs/")
    file(MAKE_DIRECTORY "${_stub_dir}")
    file(CREATE_LINK "${_stub}" "${_stub_dir}/libcuda.so.1" SYMBOLIC)
  endif()
  add_executable(kdem_device_run device_run.cpp)
  target_link_libraries(kdem_device_run PRIVATE ${CMAKE_DL_LIBS})
  # A fixed path (CROSSCOMPILING_EMULATOR takes no generator expressions before CMake 3.29),
  # beside cuda-stub/, where the launcher looks for the stub.
  set_target_properties(kdem_device_run PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
  set(KDEM_TEST_LAUNCHER "${CMAKE_CURRENT_BINARY_DIR}/kdem_device_run")
  message(STATUS "tests: GPU build (Kokkos devices ${Kokkos_DEVICES}): every test but "
                 "${KDEM_TESTS_WITHOUT_DEVICE} has label gpu and is skipped where no CUDA device is present")

  function(_kdem_mark_device_test name)
    get_property(_labels TEST "${name}" PROPERTY LABELS)
    if(NOT "gpu" IN_LIST _labels)
      set_property(TEST "${name}" APPEND PROPERTY LABELS gpu)
    endif()
    set_property(TEST "${name}" PROPERTY SKIP_RETURN_CODE 4)
  endfunction()

  # add_test(NAME n COMMAND cmd ...) everywhere (tests/*, perf/): cmd runs through the launcher;
  # the label and the skip code are set at the end of the calling directory, after its own
  # set_tests_properties (which replaces LABELS).
  # (Global properties: the function also runs in other directories, e.g. perf/.)
  set_property(GLOBAL PROPERTY KDEM_TEST_LAUNCHER "${KDEM_TEST_LAUNCHER}")
  set_property(GLOBAL PROPERTY KDEM_TESTS_WITHOUT_DEVICE "${KDEM_TESTS_WITHOUT_DEVICE}")
  function(add_test)
    cmake_parse_arguments(PARSE_ARGV 0 _kat "COMMAND_EXPAND_LISTS" "NAME;WORKING_DIRECTORY" "COMMAND;CONFIGURATIONS")
    get_property(_launcher GLOBAL PROPERTY KDEM_TEST_LAUNCHER)
    get_property(_free GLOBAL PROPERTY KDEM_TESTS_WITHOUT_DEVICE)
    if(NOT _kat_NAME OR NOT _kat_COMMAND OR _kat_NAME IN_LIST _free)
      _add_test(${ARGV})
      return()
    endif()
    list(GET _kat_COMMAND 0 _exe)
    if(TARGET "${_exe}")
      list(REMOVE_AT _kat_COMMAND 0)
      list(INSERT _kat_COMMAND 0 "$<TARGET_FILE:${_exe}>")
    endif()
    set(_extra "")
    if(_kat_WORKING_DIRECTORY)
      list(APPEND _extra WORKING_DIRECTORY "${_kat_WORKING_DIRECTORY}")
    endif()
    if(_kat_CONFIGURATIONS)
      list(APPEND _extra CONFIGURATIONS ${_kat_CONFIGURATIONS})
    endif()
    if(_kat_COMMAND_EXPAND_LISTS)
      list(APPEND _extra COMMAND_EXPAND_LISTS)
    endif()
    _add_test(NAME "${_kat_NAME}" COMMAND "${_launcher}" ${_kat_COMMAND} ${_extra})
    cmake_language(EVAL CODE "cmake_language(DEFER CALL _kdem_mark_device_test [==[${_kat_NAME}]==])")
  endfunction()
endif()

# main() + Kokkos listener, compiled once (and once more with MPI for the MPI tests).
add_library(kdem_test_main STATIC kokkos_listener.cpp)
target_link_libraries(kdem_test_main PUBLIC Catch2::Catch2 Kokkos::kokkos)
target_compile_definitions(kdem_test_main PRIVATE KDEM_TEST_MPI=0)
if(KDEM_ENABLE_MPI)
  add_library(kdem_test_main_mpi STATIC kokkos_listener.cpp)
  target_link_libraries(kdem_test_main_mpi PUBLIC Catch2::Catch2 Kokkos::kokkos MPI::MPI_CXX)
  target_compile_definitions(kdem_test_main_mpi PRIVATE KDEM_TEST_MPI=1)
endif()

function(kdem_add_test name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "THREADS;TIMEOUT" "SOURCES;LABELS;LIBS;MPI_RANKS")
  if(arg_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "kdem_add_test(${name}): unknown arguments ${arg_UNPARSED_ARGUMENTS}")
  endif()
  if(NOT arg_SOURCES)
    message(FATAL_ERROR "kdem_add_test(${name}): SOURCES is required")
  endif()
  if(NOT arg_THREADS)
    set(arg_THREADS 1)
  endif()
  if(NOT arg_TIMEOUT)
    set(arg_TIMEOUT 300)
  endif()
  # The folder name (unit, verification, mpi) is always a label.
  get_filename_component(_folder "${CMAKE_CURRENT_SOURCE_DIR}" NAME)
  set(_labels ${_folder} ${arg_LABELS})
  list(REMOVE_DUPLICATES _labels)

  add_executable(${name} ${arg_SOURCES})
  target_link_libraries(${name} PRIVATE kdem::kdem ${arg_LIBS})
  set(_skip "")
  if(KDEM_DEVICE_TESTS)
    # Discovery and every discovered test run through the launcher (see the top of this file).
    set_target_properties(${name} PROPERTIES CROSSCOMPILING_EMULATOR "${KDEM_TEST_LAUNCHER}")
    add_dependencies(${name} kdem_device_run)
    list(APPEND _labels gpu)
    set(_skip SKIP_RETURN_CODE 4)
  endif()

  if(arg_MPI_RANKS)
    if(NOT KDEM_ENABLE_MPI)
      message(STATUS "kdem_add_test(${name}): MPI is off, test not added")
      set_target_properties(${name} PROPERTIES EXCLUDE_FROM_ALL ON)
      return()
    endif()
    target_link_libraries(${name} PRIVATE kdem_test_main_mpi)
    foreach(_np IN LISTS arg_MPI_RANKS)
      add_test(NAME "${name}_np${_np}"
        COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${_np} ${MPIEXEC_PREFLAGS}
                $<TARGET_FILE:${name}> ${MPIEXEC_POSTFLAGS})
      math(EXPR _procs "${_np} * ${arg_THREADS}")
      # OpenMPI refuses root (CI runs as root) and more ranks than cores unless told.
      set_tests_properties("${name}_np${_np}" PROPERTIES
        LABELS "${_labels}" PROCESSORS ${_procs} TIMEOUT ${arg_TIMEOUT}
        ENVIRONMENT "OMP_NUM_THREADS=${arg_THREADS};OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1")
    endforeach()
    return()
  endif()

  target_link_libraries(${name} PRIVATE kdem_test_main)
  # catch_discover_tests flattens PROPERTIES into one list, so list values (several labels)
  # are set afterwards by a script that ctest runs once the discovered tests exist.
  catch_discover_tests(${name}
    TEST_PREFIX "${name}:"
    PROPERTIES TIMEOUT ${arg_TIMEOUT} PROCESSORS ${arg_THREADS}
               ENVIRONMENT "OMP_NUM_THREADS=${arg_THREADS}" ${_skip}
    DISCOVERY_TIMEOUT 60)
  # ${name}_TESTS is a CMake list, so a test name with a ';' in it arrives in pieces: every
  # name starts with the prefix "${name}:", and a piece without it continues the name before
  # (without this, such tests had no labels at all: not even gpu in a CUDA build).
  set(_script "${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake")
  file(WRITE "${_script}"
    "# Generated by kdem_add_test: labels for every discovered test of ${name}\n"
    "# (${name}_TESTS is set by the catch_discover_tests include file, which ctest reads first).\n"
    "set(_kdem_t \"\")\n"
    "foreach(_p IN LISTS ${name}_TESTS)\n"
    "  if(_p MATCHES \"^${name}:\")\n"
    "    if(NOT _kdem_t STREQUAL \"\")\n"
    "      set_tests_properties(\"\${_kdem_t}\" PROPERTIES LABELS \"${_labels}\")\n"
    "    endif()\n"
    "    set(_kdem_t \"\${_p}\")\n"
    "  else()\n"
    "    string(APPEND _kdem_t \";\${_p}\")\n"
    "  endif()\n"
    "endforeach()\n"
    "if(NOT _kdem_t STREQUAL \"\")\n"
    "  set_tests_properties(\"\${_kdem_t}\" PROPERTIES LABELS \"${_labels}\")\n"
    "endif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${_script}")
endfunction()

# A test that reads HDF5 files itself (io/hdf5_io.hpp): HDF5's headers and libraries, when the
# build has HDF5 and the test exists.
function(kdem_test_uses_hdf5 name)
  if(NOT KDEM_ENABLE_HDF5 OR NOT TARGET ${name})
    return()
  endif()
  if(TARGET hdf5::hdf5)
    target_link_libraries(${name} PRIVATE hdf5::hdf5)
  else()
    target_link_libraries(${name} PRIVATE ${HDF5_C_LIBRARIES} ${HDF5_LIBRARIES})
    target_include_directories(${name} PRIVATE ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
    target_compile_definitions(${name} PRIVATE ${HDF5_C_DEFINITIONS} ${HDF5_DEFINITIONS})
  endif()
endfunction()

# Tests of minutes (label long) are registered only with -DKDEM_LONG_TESTS=ON; run them with
# ctest -L long.
option(KDEM_LONG_TESTS "register the long tests (label long)" OFF)
add_subdirectory(unit)
add_subdirectory(verification)
add_subdirectory(mpi)
add_subdirectory(stability)

# Install kdem into a scratch prefix and build a consumer with find_package(kdem) (~1 minute).
add_test(NAME install_consumer
  COMMAND "${CMAKE_COMMAND}"
    "-DKDEM_BUILD_DIR=${PROJECT_BINARY_DIR}"
    "-DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/install_consumer"
    "-DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_consumer"
    "-DGENERATOR=${CMAKE_GENERATOR}"
    "-DCXX_COMPILER=${CMAKE_CXX_COMPILER}"
    "-DBUILD_TYPE=${CMAKE_BUILD_TYPE}"
    -P "${CMAKE_CURRENT_SOURCE_DIR}/install_consumer/run.cmake")
set_tests_properties(install_consumer PROPERTIES
  LABELS install TIMEOUT 600)
