# The API reference (docs/api.md, "API reference"): target kdem_api_docs, outside `all`, runs
# Doxygen (Debian package doxygen) over the public headers into build/docs/api/html; any
# Doxygen warning fails it (CI builds it). Without Doxygen the target says how to get it.
set(KDEM_PUBLIC_HEADERS
  core/simulation.hpp core/stage.hpp core/state_io.hpp core/particles.hpp core/vec3.hpp
  core/types.hpp core/error.hpp
  io/scene_reader.hpp io/scene.hpp io/build_simulation.hpp io/checkpoint.hpp
  boundary/phase.hpp boundary/wall_stage.hpp boundary/wall.hpp)
find_package(Doxygen QUIET)
if(DOXYGEN_FOUND)
  set(KDEM_API_DOCS_DIR "${PROJECT_BINARY_DIR}/docs/api")
  set(KDEM_API_DOCS_INPUT "")
  foreach(_h IN LISTS KDEM_PUBLIC_HEADERS)
    string(APPEND KDEM_API_DOCS_INPUT " \"${PROJECT_SOURCE_DIR}/${_h}\"")
  endforeach()
  configure_file("${PROJECT_SOURCE_DIR}/docs/Doxyfile.in" "${PROJECT_BINARY_DIR}/docs/Doxyfile" @ONLY)
  list(TRANSFORM KDEM_PUBLIC_HEADERS PREPEND "${PROJECT_SOURCE_DIR}/" OUTPUT_VARIABLE _kdem_header_paths)
  add_custom_command(OUTPUT "${KDEM_API_DOCS_DIR}/html/index.html"
    COMMAND "${CMAKE_COMMAND}" -E remove_directory "${KDEM_API_DOCS_DIR}"
    COMMAND "${DOXYGEN_EXECUTABLE}" "${PROJECT_BINARY_DIR}/docs/Doxyfile"
    DEPENDS ${_kdem_header_paths} "${PROJECT_SOURCE_DIR}/docs/Doxyfile.in"
    COMMENT "API reference (Doxygen): ${KDEM_API_DOCS_DIR}/html/index.html"
    VERBATIM)
  add_custom_target(kdem_api_docs DEPENDS "${KDEM_API_DOCS_DIR}/html/index.html")
  unset(_kdem_header_paths)
else()
  add_custom_target(kdem_api_docs
    COMMAND "${CMAKE_COMMAND}" -E echo "kdem_api_docs needs Doxygen: apt-get install doxygen, then reconfigure"
    COMMAND "${CMAKE_COMMAND}" -E false
    VERBATIM)
endif()
