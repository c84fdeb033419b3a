# Scene reader, grain sources (generator, CSV), thermo log, summary, progress, and the
# scene -> Simulation builder.
#
# toml++ is used header-only inside the scene reader's sources only (KDEM_TOML_SOURCES below,
# TOML_HEADER_ONLY=1), so kdem_io has no link-time or exported package dependency on it: only
# its headers are needed at build time
# (Debian: libtomlplusplus-dev; or set KDEM_TOMLPLUSPLUS_INCLUDE_DIR to any toml++ v3 checkout).
find_path(KDEM_TOMLPLUSPLUS_INCLUDE_DIR toml++/toml.h
  DOC "Directory that holds toml++/toml.h (toml++ v3, header-only use)")
if(NOT KDEM_TOMLPLUSPLUS_INCLUDE_DIR)
  message(FATAL_ERROR "toml++ headers not found (toml++/toml.h): install libtomlplusplus-dev "
                      "(scripts/setup.sh does) or set KDEM_TOMLPLUSPLUS_INCLUDE_DIR")
endif()
# CUDA builds (nvcc compiles these sources too): a copy of toml++ that nvcc 13 translates
# correctly (cmake/kdemTomlForNvcc.cmake); other builds use KDEM_TOMLPLUSPLUS_INCLUDE_DIR as is.
include(kdemTomlForNvcc)
kdem_toml_for_nvcc("${KDEM_TOMLPLUSPLUS_INCLUDE_DIR}" KDEM_TOML_INCLUDE_DIR)

add_library(kdem_io
  number_format.cpp
  json_writer.cpp
  output_file.cpp
  input_limits.cpp
  grain_sources.cpp
  size_distribution.cpp
  grain_hdf5.cpp
  toml_access.cpp
  scene_reader.cpp
  build_simulation.cpp
  thermo_log.cpp
  signal_log.cpp             # DIR/signals.csv: the receivers' signals
  summary.cpp
  progress.cpp
  progress_columns.cpp
  until_display.cpp
  scene_walls.cpp
  scene_cell.cpp
  bond_events.cpp
  hdf5_io.cpp
  hdf5_digest.cpp
  checkpoint.cpp
  cell_volume.cpp
  contact_frame.cpp
  contact_vtk.cpp
  series.cpp
  series_frames.cpp
  vtk_output.cpp
  run_outputs.cpp
  run_report.cpp
)
add_library(kdem::io ALIAS kdem_io)
target_include_directories(kdem_io PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:include/kdem>)
# toml++ is private to the scene reader's units (every source that includes io/toml.hpp, directly
# or through io/scene_*.hpp: list it here, or a CUDA build compiles it against the unpatched
# toml++ and fails). Its directory is added only when it is not one the compiler searches anyway
# (-isystem /usr/include breaks the C++ headers' #include_next).
set(KDEM_TOML_SOURCES toml_access.cpp scene_reader.cpp scene_walls.cpp scene_cell.cpp)
set_source_files_properties(${KDEM_TOML_SOURCES} PROPERTIES COMPILE_DEFINITIONS "TOML_HEADER_ONLY=1")
if(NOT KDEM_TOML_INCLUDE_DIR IN_LIST CMAKE_CXX_IMPLICIT_INCLUDE_DIRECTORIES)
  set_source_files_properties(${KDEM_TOML_SOURCES} PROPERTIES INCLUDE_DIRECTORIES "${KDEM_TOML_INCLUDE_DIR}")
endif()
target_compile_features(kdem_io PUBLIC cxx_std_17)
if(TARGET kdem_boundary)
  target_link_libraries(kdem_io PUBLIC kdem::boundary)
endif()
target_link_libraries(kdem_io PUBLIC kdem::contact)

# HDF5 (checkpoints, time series) and VTK (XML output). Both are optional
# (KDEM_HAVE_HDF5 / KDEM_HAVE_VTK in core/kdem_config.hpp); without them the sources compile
# to stubs that report the missing feature as an InputError. PRIVATE: no kdem header
# includes hdf5.h or VTK headers (kdemConfig.cmake finds both for the link-only dependency).
if(KDEM_ENABLE_HDF5)
  if(TARGET hdf5::hdf5)
    target_link_libraries(kdem_io PRIVATE hdf5::hdf5)
  else()
    target_include_directories(kdem_io PRIVATE ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
    target_compile_definitions(kdem_io PRIVATE ${HDF5_C_DEFINITIONS} ${HDF5_DEFINITIONS})
    target_link_libraries(kdem_io PRIVATE ${HDF5_C_LIBRARIES} ${HDF5_LIBRARIES})
  endif()
endif()
if(KDEM_ENABLE_VTK)
  target_link_libraries(kdem_io PRIVATE VTK::CommonCore VTK::CommonDataModel VTK::IOXML VTK::IOParallelXML)
  if(TARGET VTK::ParallelMPI)
    target_link_libraries(kdem_io PRIVATE VTK::ParallelMPI)
  endif()
endif()
