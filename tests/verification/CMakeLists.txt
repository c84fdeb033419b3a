# Verification tests against closed forms and oracles (label "verification"). Append e.g.
#   kdem_add_test(test_hooke_collision SOURCES test_hooke_collision.cpp)
# See tests/CMakeLists.txt for all options.
kdem_add_test(test_hooke_collision SOURCES test_hooke_collision.cpp LABELS contact)
kdem_add_test(test_hertz_impact SOURCES test_hertz_impact.cpp LABELS contact)
kdem_add_test(test_mindlin_tangential SOURCES test_mindlin_tangential.cpp LABELS contact)
kdem_add_test(test_rolling_resistance SOURCES test_rolling_resistance.cpp LABELS contact)
kdem_add_test(test_damping SOURCES test_damping.cpp LABELS contact)
kdem_add_test(test_leave_it_out SOURCES test_leave_it_out.cpp LABELS contact)
kdem_add_test(test_wall_contact SOURCES test_wall_contact.cpp LABELS walls)
kdem_add_test(test_wall_servo SOURCES test_wall_servo.cpp LABELS walls)
# [[phase]] contact changes: friction and rolling resistance at a phase start.
kdem_add_test(test_phase_contact SOURCES test_phase_contact.cpp LABELS walls contact)
# Laguerre cells and the membrane. Voro++ (Debian voro++-dev) is a test-only
# oracle: found here, linked only into this test, never into the library.
find_library(KDEM_VORO_LIBRARY NAMES voro++ DOC "Voro++ library (test oracle only)")
find_path(KDEM_VORO_INCLUDE_DIR voro++/voro++.hh DOC "Directory holding voro++/voro++.hh")
if(KDEM_VORO_LIBRARY AND KDEM_VORO_INCLUDE_DIR)
  kdem_add_test(test_laguerre_voro SOURCES test_laguerre_voro.cpp LIBS ${KDEM_VORO_LIBRARY} LABELS membrane)
  # kdem voronoi's columns against Voro++ (the test runs the kdem binary).
  target_compile_definitions(test_laguerre_voro PRIVATE "KDEM_EXE=\"$<TARGET_FILE:kdem>\"")
  add_dependencies(test_laguerre_voro kdem)
  # Per-grain cell volumes (io/cell_volume, series field cell_volume) vs Voro++.
  kdem_add_test(test_cell_volume SOURCES test_cell_volume.cpp LIBS ${KDEM_VORO_LIBRARY} LABELS io membrane)
else()
  message(STATUS "Voro++ not found: test_laguerre_voro (Laguerre cells vs Voro++) is not built")
endif()
kdem_add_test(test_membrane_pressure SOURCES test_membrane_pressure.cpp LABELS membrane)
kdem_add_test(test_membrane_state SOURCES test_membrane_state.cpp LABELS membrane)
kdem_add_test(test_sample_stress SOURCES test_sample_stress.cpp LABELS stress)
kdem_add_test(test_lab_measures SOURCES test_lab_measures.cpp LABELS stress)
# Per-contact output and per-grain stress in closed form (docs/output.md "Contacts").
kdem_add_test(test_contact_output SOURCES test_contact_output.cpp LABELS stress io contacts)
kdem_test_uses_hdf5(test_contact_output)
if(KDEM_ENABLE_VTK)
  kdem_add_test(test_contact_vtk SOURCES test_contact_vtk.cpp LABELS io vtk contacts LIBS VTK::IOXML VTK::CommonDataModel)
endif()
# The seed's test on scenes/membrane (~20-40 s on one busy core). Its bulging compression to 10 %
# axial strain (Catch2 tag [bulge], hidden from discovery: ~7 CPU s, 6,540 steps) is
# the ctest test_membrane_seed:bulge, label long, registered with -DKDEM_LONG_TESTS=ON.
kdem_add_test(test_membrane_seed SOURCES test_membrane_seed.cpp LABELS membrane TIMEOUT 300)
target_compile_definitions(test_membrane_seed PRIVATE "KDEM_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")
if(KDEM_LONG_TESTS)
  add_test(NAME test_membrane_seed:bulge COMMAND test_membrane_seed "[bulge]")
  set_tests_properties(test_membrane_seed:bulge PROPERTIES LABELS "long;membrane;verification" TIMEOUT 1800
    ENVIRONMENT "OMP_NUM_THREADS=1;OMP_PROC_BIND=false")
endif()
# Membrane faces as VTK polygons read back with vtkXMLPolyDataReader.
if(KDEM_ENABLE_VTK)
  kdem_add_test(test_membrane_vtk SOURCES test_membrane_vtk.cpp LABELS membrane vtk LIBS VTK::IOXML VTK::CommonDataModel)
endif()
# kdem voronoi on the example grain file: the cells fill the container.
add_test(NAME kdem_voronoi_cli
  COMMAND kdem voronoi ${PROJECT_SOURCE_DIR}/scenes/examples/grains.csv
          --out ${CMAKE_CURRENT_BINARY_DIR}/voronoi_cells.csv --threads 1)
set_tests_properties(kdem_voronoi_cli PROPERTIES LABELS "verification;membrane;cli" TIMEOUT 60
  PASS_REGULAR_EXPRESSION "cell volumes sum to (1 |0\\.99999999999|1\\.0000000000)[^,]*, 0 empty cells"
  ENVIRONMENT "OMP_NUM_THREADS=1;OMP_PROC_BIND=false")
# Parallel bonds
kdem_add_test(test_parallel_bond SOURCES test_parallel_bond.cpp LABELS bond)
kdem_add_test(test_bonded_sample SOURCES test_bonded_sample.cpp LABELS bond)
kdem_add_test(test_bond_scenes SOURCES test_bond_scenes.cpp LABELS bond cli)
target_compile_definitions(test_bond_scenes PRIVATE "KDEM_EXE=\"$<TARGET_FILE:kdem>\"" "KDEM_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")
add_dependencies(test_bond_scenes kdem)
kdem_add_test(test_peer_lammps SOURCES test_peer_lammps.cpp LABELS contact peer)
# What a step costs the host between rebuilds (allocations, copies, kernel launches).
kdem_add_test(test_step_budget SOURCES test_step_budget.cpp LABELS core)
target_compile_definitions(test_step_budget PRIVATE "KDEM_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")
kdem_add_test(test_periodic_cell SOURCES test_periodic_cell.cpp LABELS cell)
# Wave propagation: a driven chain's pulse speed against d sqrt(k/m), driven groups, receivers
# (signals.csv) and their restart (scenes/verification/wave_chain.toml).
# nvcc's front end (cudafe++) does not finish this file (as tests/unit's test_user_columns: over 8
# minutes at 100 % CPU); it drives the kdem binary and has no device code, so the CUDA build
# leaves it out and the CPU builds run it.
if(NOT "CUDA" IN_LIST Kokkos_DEVICES)
  kdem_add_test(test_wave_chain SOURCES test_wave_chain.cpp LABELS waves cli TIMEOUT 120)
  target_compile_definitions(test_wave_chain PRIVATE "KDEM_EXE=\"$<TARGET_FILE:kdem>\"" "KDEM_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")
  add_dependencies(test_wave_chain kdem)
endif()
