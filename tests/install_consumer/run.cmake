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
