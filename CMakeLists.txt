cmake_minimum_required(VERSION 3.16)
# C is enabled for FindHDF5/FindMPI, which probe the C compiler; kdem itself is C++.
project(kdem VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17 CACHE STRING "C++ standard (at least 17)")
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH "${PROJECT_SOURCE_DIR}/cmake")
include(FeatureSummary)
include(kdemOptionalDependency)

# ---- Kokkos (required) -------------------------------------------------------------------------
# A user's own Kokkos (any 3.4+ release) is preferred: set Kokkos_ROOT, Kokkos_DIR or
# CMAKE_PREFIX_PATH. The prefix scripts/setup.sh builds is only the last place searched.
find_package(Kokkos 3.4 CONFIG REQUIRED
  PATHS "$ENV{KDEM_KOKKOS_PREFIX}" "$ENV{HOME}/.cache/kdem/kokkos-3.4.01-openmp")
set_package_properties(Kokkos PROPERTIES TYPE REQUIRED
  PURPOSE "Performance portability layer: every kernel and all grain state")
if(Kokkos_VERSION VERSION_GREATER_EQUAL 5.0 AND CMAKE_CXX_STANDARD LESS 20)
  message(STATUS "Kokkos ${Kokkos_VERSION} needs C++20: building kdem as C++20")
  set(CMAKE_CXX_STANDARD 20)
endif()
message(STATUS "Kokkos ${Kokkos_VERSION} from ${Kokkos_DIR} (devices: ${Kokkos_DEVICES})")

# ---- Optional dependencies: ON by default when found ------------------------------------------
kdem_optional_dependency(KDEM_ENABLE_MPI MPI
  DESCRIPTION "MPI domain decomposition (halo exchange, migration)"
  PURPOSE "Runs on several ranks"
  FIND_ARGS COMPONENTS CXX)

# Parallel HDF5 (MPI-IO) only: its headers include mpi.h, so it needs MPI as well.
set(HDF5_PREFER_PARALLEL TRUE)
kdem_optional_dependency(KDEM_ENABLE_HDF5 HDF5
  DESCRIPTION "HDF5 checkpoints and time series (parallel, MPI-IO)"
  PURPOSE "Checkpoint/restart and HDF5 output"
  REQUIRES HDF5_IS_PARALLEL KDEM_ENABLE_MPI
  FIND_ARGS COMPONENTS C)

# Only the VTK modules kdem uses: find_package(VTK) without components also requires the Qt
# modules, which fail on Debian 12 unless the Qt development packages are installed.
set(KDEM_VTK_VERSION_MAJOR 9)
set(KDEM_VTK_COMPONENTS CommonCore CommonDataModel IOXML IOParallelXML)
if(KDEM_ENABLE_MPI)
  list(APPEND KDEM_VTK_COMPONENTS ParallelMPI)
endif()
kdem_optional_dependency(KDEM_ENABLE_VTK VTK
  DESCRIPTION "VTK XML output (.vtp/.pvtp) through VTK's own writers"
  PURPOSE "ParaView-readable output"
  FIND_ARGS ${KDEM_VTK_VERSION_MAJOR} COMPONENTS ${KDEM_VTK_COMPONENTS})

foreach(_dep IN ITEMS MPI HDF5 VTK)
  if(KDEM_ENABLE_${_dep})
    set(KDEM_HAVE_${_dep} 1)
  else()
    set(KDEM_HAVE_${_dep} 0)
  endif()
endforeach()

# ---- Generated config header: "core/kdem_config.hpp" ------------------------------------------
set(KDEM_GIT_HASH "unknown")
find_package(Git QUIET)
if(GIT_FOUND AND EXISTS "${PROJECT_SOURCE_DIR}/.git")
  execute_process(COMMAND "${GIT_EXECUTABLE}" rev-parse --short=12 HEAD
    WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
    OUTPUT_VARIABLE _git_hash OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET
    RESULT_VARIABLE _git_rc)
  if(_git_rc EQUAL 0 AND _git_hash)
    set(KDEM_GIT_HASH "${_git_hash}")
  endif()
endif()
set(KDEM_GENERATED_INCLUDE_DIR "${PROJECT_BINARY_DIR}/include")
configure_file(cmake/kdem_config.hpp.in "${KDEM_GENERATED_INCLUDE_DIR}/core/kdem_config.hpp" @ONLY)
# The hash has a header of its own, included only where it is printed (a commit then recompiles
# those few units, not every one that includes kdem_config.hpp).
configure_file(cmake/kdem_git_hash.hpp.in "${KDEM_GENERATED_INCLUDE_DIR}/core/kdem_git_hash.hpp" @ONLY)

# ---- Warnings ----------------------------------------------------------------------------------
option(KDEM_WERROR "Treat compiler warnings as errors" OFF)
add_compile_options(-Wall -Wextra)
if(KDEM_WERROR)
  add_compile_options(-Werror)
endif()
add_feature_info(KDEM_WERROR KDEM_WERROR "warnings are errors")

# ---- Library folders (one target each; arrows are the only allowed dependencies) --------------
#   drivers -> io -> boundary -> contact -> core
add_subdirectory(core)
target_include_directories(kdem_core PUBLIC $<BUILD_INTERFACE:${KDEM_GENERATED_INCLUDE_DIR}>)
add_subdirectory(contact)
add_subdirectory(boundary)
add_subdirectory(io)
foreach(_folder IN ITEMS core contact boundary io)
  if(NOT TARGET kdem_${_folder})
    message(FATAL_ERROR "${_folder}/CMakeLists.txt must define the library target kdem_${_folder}")
  endif()
endforeach()
# kdem::kdem: the whole library (what a program links; exported as kdem::kdem).
add_library(kdem_library INTERFACE)
add_library(kdem::kdem ALIAS kdem_library)
target_link_libraries(kdem_library INTERFACE kdem_core kdem_contact kdem_boundary kdem_io)
add_subdirectory(drivers)
include(kdemInstall)
include(kdemHeaderCheck)
include(kdemApiDocs)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
add_subdirectory(perf)
add_subdirectory(examples)

feature_summary(WHAT ALL FATAL_ON_MISSING_REQUIRED_PACKAGES)
