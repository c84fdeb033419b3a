# Install rules and the exported CMake package (included by the top-level CMakeLists.txt after
# every folder's target exists). An installed kdem is used with
#   find_package(kdem 0.1 CONFIG REQUIRED)
#   target_link_libraries(app PRIVATE kdem::kdem)      # or kdem::core, kdem::contact, ...
# Headers install under include/kdem/<folder>/, so "core/particles.hpp" style includes work
# unchanged outside the tree.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(KDEM_INSTALL_CMAKEDIR "${CMAKE_INSTALL_LIBDIR}/cmake/kdem" CACHE STRING
  "Where kdemConfig.cmake is installed (relative to the prefix)")

# One library target per folder, exported as kdem::<folder>; kdem::kdem (kdem_library, defined
# in the top-level CMakeLists.txt) links them all.
set(_kdem_libs "")
foreach(_folder IN ITEMS core contact boundary io)
  set_target_properties(kdem_${_folder} PROPERTIES EXPORT_NAME ${_folder})
  list(APPEND _kdem_libs kdem_${_folder})
endforeach()
set_target_properties(kdem_library PROPERTIES EXPORT_NAME kdem)

install(TARGETS ${_kdem_libs} kdem_library
  EXPORT kdemTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/kdem)
if(TARGET kdem)
  install(TARGETS kdem RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

install(DIRECTORY core contact boundary io
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/kdem
  FILES_MATCHING PATTERN "*.hpp" PATTERN "*.h")
install(FILES "${KDEM_GENERATED_INCLUDE_DIR}/core/kdem_config.hpp"
              "${KDEM_GENERATED_INCLUDE_DIR}/core/kdem_git_hash.hpp"
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/kdem/core)

install(EXPORT kdemTargets
  NAMESPACE kdem::
  FILE kdemTargets.cmake
  DESTINATION ${KDEM_INSTALL_CMAKEDIR})
configure_package_config_file(
  "${PROJECT_SOURCE_DIR}/cmake/kdemConfig.cmake.in"
  "${PROJECT_BINARY_DIR}/cmake/kdemConfig.cmake"
  INSTALL_DESTINATION ${KDEM_INSTALL_CMAKEDIR})
# 0.x: minor versions may break the API.
write_basic_package_version_file(
  "${PROJECT_BINARY_DIR}/cmake/kdemConfigVersion.cmake"
  VERSION ${PROJECT_VERSION}
  COMPATIBILITY SameMinorVersion)
install(FILES
  "${PROJECT_BINARY_DIR}/cmake/kdemConfig.cmake"
  "${PROJECT_BINARY_DIR}/cmake/kdemConfigVersion.cmake"
  DESTINATION ${KDEM_INSTALL_CMAKEDIR})

# What a user of an installed kdem reads and starts from: the documentation (docs/*.md and the
# figures they show, README.md, CHANGELOG.md) and the example drivers (a CMake project of their
# own) in share/doc/kdem, the example scenes in
# share/kdem/scenes and the plotting and analysis scripts in share/kdem/scripts (`kdem --help` names
# docs/scenes.md: installed as share/doc/kdem/scenes.md).
install(FILES README.md CHANGELOG.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY examples/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples USE_SOURCE_PERMISSIONS)
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR}
  PATTERN "perf" EXCLUDE)
install(DIRECTORY scenes/ DESTINATION ${CMAKE_INSTALL_DATADIR}/kdem/scenes USE_SOURCE_PERMISSIONS
  FILES_MATCHING PATTERN "*.toml" PATTERN "*.csv" PATTERN "*.py" PATTERN "*.md"
  PATTERN "out" EXCLUDE)
file(GLOB _kdem_user_scripts CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/scripts/plot*.py")
install(PROGRAMS ${_kdem_user_scripts} "${PROJECT_SOURCE_DIR}/scripts/wave_analysis.py"
  "${PROJECT_SOURCE_DIR}/scripts/thermo_series.py"
  DESTINATION ${CMAKE_INSTALL_DATADIR}/kdem/scripts)
unset(_kdem_user_scripts)
