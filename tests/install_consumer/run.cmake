# ctest "install_consumer" (tests/CMakeLists.txt):
# installs the kdem build into a scratch prefix, then configures, builds and runs the consumer
# project in this folder against it. Variables: KDEM_BUILD_DIR, CONSUMER_SOURCE_DIR, WORK_DIR,
# GENERATOR, CXX_COMPILER, BUILD_TYPE.
foreach(_v KDEM_BUILD_DIR CONSUMER_SOURCE_DIR WORK_DIR GENERATOR CXX_COMPILER BUILD_TYPE)
  if(NOT DEFINED ${_v})
    message(FATAL_ERROR "run.cmake: ${_v} not set")
  endif()
endforeach()

function(run_step what)
  message(STATUS "install test: ${what}: ${ARGN}")
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "install test: ${what} failed (${rc})")
  endif()
endfunction()

file(REMOVE_RECURSE "${WORK_DIR}")
set(_prefix "${WORK_DIR}/prefix")
run_step("install kdem" "${CMAKE_COMMAND}" --install "${KDEM_BUILD_DIR}" --prefix "${_prefix}")
# Nothing from the source or build tree may leak into the installed package.
file(GLOB_RECURSE _cmake_files "${_prefix}/*.cmake")
foreach(_f IN LISTS _cmake_files)
  file(READ "${_f}" _text)
  string(FIND "${_text}" "${KDEM_BUILD_DIR}" _pos)
  if(NOT _pos EQUAL -1)
    message(FATAL_ERROR "install test: ${_f} refers to the build tree ${KDEM_BUILD_DIR}")
  endif()
endforeach()
run_step("configure consumer" "${CMAKE_COMMAND}" -S "${CONSUMER_SOURCE_DIR}" -B "${WORK_DIR}/build"
  -G "${GENERATOR}" "-DCMAKE_CXX_COMPILER=${CXX_COMPILER}" "-DCMAKE_BUILD_TYPE=${BUILD_TYPE}"
  "-DCMAKE_PREFIX_PATH=${_prefix}")
run_step("build consumer" "${CMAKE_COMMAND}" --build "${WORK_DIR}/build")
run_step("run consumer" "${WORK_DIR}/build/consumer")

# What a user starts from beside the library: docs, example scenes and plotting scripts.
foreach(_f "share/doc/kdem/README.md" "share/doc/kdem/CHANGELOG.md" "share/doc/kdem/scenes.md"
           "share/doc/kdem/output.md" "share/kdem/scenes/default.toml" "share/kdem/scripts/plot.py"
           "share/kdem/scripts/thermo_series.py")
  if(NOT EXISTS "${_prefix}/${_f}")
    message(FATAL_ERROR "install test: ${_prefix}/${_f} is not installed")
  endif()
endforeach()
if(EXISTS "${_prefix}/share/doc/kdem/perf")
  message(FATAL_ERROR "install test: the raw measurement logs (docs/perf) are installed")
endif()
run_step("installed plotting script" python3 "${_prefix}/share/kdem/scripts/plot.py" --help)
run_step("installed kdem checks an installed scene"
  "${_prefix}/bin/kdem" check "${_prefix}/share/kdem/scenes/default.toml")

# The installed example drivers build against the installed kdem, as a project of their own.
set(_examples "${_prefix}/share/doc/kdem/examples")
run_step("configure installed examples" "${CMAKE_COMMAND}" -S "${_examples}" -B "${WORK_DIR}/examples"
  -G "${GENERATOR}" "-DCMAKE_CXX_COMPILER=${CXX_COMPILER}" "-DCMAKE_BUILD_TYPE=${BUILD_TYPE}"
  "-DCMAKE_PREFIX_PATH=${_prefix}")
run_step("build installed examples" "${CMAKE_COMMAND}" --build "${WORK_DIR}/examples")
run_step("run an installed example" "${WORK_DIR}/examples/kdem_example_body_force_stage")

# One version everywhere: kdem --version, the header the consumer printed, the package version.
file(GLOB _version_file "${_prefix}/lib*/cmake/kdem/kdemConfigVersion.cmake")
file(STRINGS "${_version_file}" _pv REGEX "^set\\(PACKAGE_VERSION \"[0-9.]+\"\\)$")
string(REGEX REPLACE "^set\\(PACKAGE_VERSION \"([0-9.]+)\"\\)$" "\\1" _package_version "${_pv}")
execute_process(COMMAND "${_prefix}/bin/kdem" --version OUTPUT_VARIABLE _kdem_version_text RESULT_VARIABLE rc)
string(FIND "${_kdem_version_text}" "kdem ${_package_version}" _pos)
if(NOT rc EQUAL 0 OR _package_version STREQUAL "" OR _pos EQUAL -1)
  message(FATAL_ERROR "install test: package version '${_package_version}' but kdem --version says: ${_kdem_version_text}")
endif()
message(STATUS "install test: package version ${_package_version} = kdem --version")

# A consumer without one of kdem's dependencies gets a message naming it and its provider.
file(GLOB _config_file "${_prefix}/lib*/cmake/kdem/kdemConfig.cmake")
file(STRINGS "${_config_file}" _have_vtk REGEX "set\\(KDEM_HAVE_VTK 1\\)")
if(_have_vtk)
  execute_process(COMMAND "${CMAKE_COMMAND}" -S "${CONSUMER_SOURCE_DIR}" -B "${WORK_DIR}/build-no-vtk"
    -G "${GENERATOR}" "-DCMAKE_CXX_COMPILER=${CXX_COMPILER}" "-DCMAKE_PREFIX_PATH=${_prefix}"
    -DCMAKE_DISABLE_FIND_PACKAGE_VTK=ON
    RESULT_VARIABLE rc OUTPUT_VARIABLE _out ERROR_VARIABLE _err)
  string(REGEX REPLACE "[ \t\r\n]+" " " _said "${_out}${_err}")  # CMake wraps the message
  string(FIND "${_said}" "was built with VTK" _p1)
  string(FIND "${_said}" "libvtk9-dev" _p2)
  if(rc EQUAL 0 OR _p1 EQUAL -1 OR _p2 EQUAL -1)
    message(FATAL_ERROR "install test: configure without VTK: exit ${rc}, output:\n${_out}${_err}")
  endif()
  message(STATUS "install test: a consumer without VTK is told to install libvtk9-dev")
endif()
