# Walls (fixed, translating, servo-controlled), their expressions (muparser), multi-phase runs
# and grain removal.
#
# muparser (Debian libmuparser-dev) is used only inside expression.cpp; kdem_boundary links it
# PRIVATE (a static kdem_boundary exports it as a link-only dependency).
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(KDEM_MUPARSER QUIET muparser)
endif()
find_path(KDEM_MUPARSER_INCLUDE_DIR muParser.h HINTS ${KDEM_MUPARSER_INCLUDE_DIRS}
  PATH_SUFFIXES muparser DOC "Directory that holds muParser.h")
find_library(KDEM_MUPARSER_LIBRARY NAMES muparser HINTS ${KDEM_MUPARSER_LIBRARY_DIRS}
  DOC "The muparser library")
if(NOT KDEM_MUPARSER_INCLUDE_DIR OR NOT KDEM_MUPARSER_LIBRARY)
  message(FATAL_ERROR "muparser not found (muParser.h, libmuparser): install libmuparser-dev "
                      "or set KDEM_MUPARSER_INCLUDE_DIR and KDEM_MUPARSER_LIBRARY")
endif()
message(STATUS "muparser: ${KDEM_MUPARSER_LIBRARY}")

add_library(kdem_boundary
  expression.cpp
  wall_stage.cpp
  wall_overlap.cpp           # grain-wall overlap limit (Stage::check_overlap)
  wall_factory.cpp
  grain_removal.cpp
  phase.cpp
  group_drive.cpp            # driven [[group]] velocities and displacements (expressions of time)
  receivers.cpp              # [output] receivers: the signals of DIR/signals.csv
  laguerre_tessellation.cpp  # Laguerre cells, membrane
  membrane_stage.cpp
  grain_gather.cpp           # completing Laguerre cells over MPI (membrane, io/cell_volume)
  sample_stress.cpp          # average stress (thermo)
  periodic_cell.cpp          # deforming periodic cell
  stress_invariants.cpp      # principal stresses, p, q (Eigen, host only)
  sample_strain.cpp          # strain of the sample extent (thermo, expressions)
  packing_measures.cpp       # void ratio, coordination, fabric, unbalanced force (thermo)
  sample_variables.cpp       # the sample measures in wall target expressions
  scene_variables.cpp        # [variables]: resolution, definition in expressions
  user_columns.cpp           # [[output.column]]: user columns of thermo.csv
)
add_library(kdem::boundary ALIAS kdem_boundary)
target_include_directories(kdem_boundary PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:include/kdem>)
# (A default system directory such as /usr/include must not be added: it breaks #include_next.)
if(NOT KDEM_MUPARSER_INCLUDE_DIR IN_LIST CMAKE_CXX_IMPLICIT_INCLUDE_DIRECTORIES)
  target_include_directories(kdem_boundary SYSTEM PRIVATE "${KDEM_MUPARSER_INCLUDE_DIR}")
endif()
target_compile_features(kdem_boundary PUBLIC cxx_std_17)
target_link_libraries(kdem_boundary PUBLIC kdem::contact PRIVATE ${KDEM_MUPARSER_LIBRARY})
# Eigen (Debian libeigen3-dev, header only): the self-adjoint 3 x 3 eigensolver of
# stress_invariants.cpp; private (no kdem header includes it), so nothing links it.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
set_package_properties(Eigen3 PROPERTIES TYPE REQUIRED PURPOSE "Principal stresses (host-side 3 x 3 eigensolver)")
target_link_libraries(kdem_boundary PRIVATE $<BUILD_INTERFACE:Eigen3::Eigen>)
