cmake_minimum_required(VERSION 3.16)
project(kdem VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17 CACHE STRING "C++ standard (at least 17)")
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# A user's own Kokkos (any 3.4+ release) is preferred: set Kokkos_ROOT or CMAKE_PREFIX_PATH.
find_package(Kokkos 3.4 CONFIG REQUIRED)

add_compile_options(-Wall -Wextra)

add_subdirectory(core)
add_subdirectory(contact)
add_subdirectory(boundary)
add_subdirectory(io)
add_subdirectory(drivers)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
add_subdirectory(perf)
