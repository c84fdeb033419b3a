# Benchmarks (docs/performance.md). Each one doubles as a smoke test: tiny by default (ctest
# label "perf"), full size with options (--n, --large); results are JSON on stdout.
add_executable(kdem_bench_dense
  bench_dense.cpp
  dense_scene.cpp
  lammps_data.cpp
)
target_link_libraries(kdem_bench_dense PRIVATE kdem::core kdem::contact kdem::boundary)

if(BUILD_TESTING)
  # Built-in 16^3 lattice, 10 + 50 steps, one thread (ctest may run tests side by side).
  add_test(NAME perf.bench_dense_smoke COMMAND kdem_bench_dense --law all)
  set_tests_properties(perf.bench_dense_smoke PROPERTIES
    LABELS perf TIMEOUT 60
    PASS_REGULAR_EXPRESSION "\"law\":\"hertz-mindlin\",.*\"N\":4096,.*\"particle_steps_per_second\":[1-9]"
    ENVIRONMENT "OMP_NUM_THREADS=1;OMP_PROC_BIND=false")
  # The data reader on a tiny LAMMPS data file (Atoms # sphere + Velocities), as make_data.sh writes.
  add_test(NAME perf.bench_dense_lammps_data
    COMMAND kdem_bench_dense --data ${CMAKE_CURRENT_SOURCE_DIR}/tiny_dense.data --law all --warm 2 --steps 5)
  set_tests_properties(perf.bench_dense_lammps_data PROPERTIES
    LABELS perf TIMEOUT 60
    PASS_REGULAR_EXPRESSION "\"law\":\"hertz-mindlin\",.*\"N\":125,.*\"particle_steps_per_second\":[1-9]"
    ENVIRONMENT "OMP_NUM_THREADS=1;OMP_PROC_BIND=false")
  # --scene settle (compare_peers.sh): the same grains in a closed box of six walls under gravity.
  add_test(NAME perf.bench_settle_smoke
    COMMAND kdem_bench_dense --scene settle --data ${CMAKE_CURRENT_SOURCE_DIR}/tiny_dense.data --law all --warm 2 --steps 5)
  set_tests_properties(perf.bench_settle_smoke PROPERTIES
    LABELS perf TIMEOUT 60
    PASS_REGULAR_EXPRESSION "\"scene\":\"settle\",.*\"law\":\"hertz-mindlin\",.*\"N\":125,\"stages\":\\[[^]]*\"walls:[^]]*\\],.*\"particle_steps_per_second\":[1-9]"
    ENVIRONMENT "OMP_NUM_THREADS=1;OMP_PROC_BIND=false")
endif()

# Error against run time of Hertzian impacts (contact laws). Plot with
# perf/plot_error_vs_runtime.py; results in docs/verification.md.
add_executable(error_vs_runtime error_vs_runtime.cpp)
target_link_libraries(error_vs_runtime PRIVATE kdem::kdem)
target_include_directories(error_vs_runtime PRIVATE ${PROJECT_SOURCE_DIR}/tests/verification)

# Membrane: cost per tessellated cell and share of a step, and the
# update_every sweep (plot with perf/plot_membrane_sweep.py). Smoke test: a tiny block.
add_executable(kdem_bench_membrane membrane_bench.cpp)
target_link_libraries(kdem_bench_membrane PRIVATE kdem::kdem)
if(BUILD_TESTING)
  add_test(NAME perf.bench_membrane_smoke COMMAND kdem_bench_membrane cost --n 500 --calls 1)
  set_tests_properties(perf.bench_membrane_smoke PROPERTIES
    LABELS "perf;membrane" TIMEOUT 120
    PASS_REGULAR_EXPRESSION "\"bench\":\"membrane_cost\",\"grains\":500,"
    ENVIRONMENT "OMP_NUM_THREADS=1;OMP_PROC_BIND=false")
endif()

if(BUILD_TESTING)
  # error_vs_runtime --quick (9 two-grain impacts, < 1 s): the 1000-steps-per-contact rows must
  # have relative errors of order 1e-7 (any 1e-6..9e-6 or larger fails the match).
  add_test(NAME perf.error_vs_runtime_quick COMMAND error_vs_runtime --quick)
  set_tests_properties(perf.error_vs_runtime_quick PROPERTIES
    LABELS "perf;contact" TIMEOUT 60
    PASS_REGULAR_EXPRESSION "co1-limestone,[^,]+,[^,]+,1000,[0-9.]+e-07,[0-9.]+e-07,[0-9.]+e-07,"
    ENVIRONMENT "OMP_NUM_THREADS=1;OMP_PROC_BIND=false")
endif()

# Memory bandwidth for the roofline estimate (docs/performance.md): a STREAM-like triad.
add_executable(kdem_stream_triad stream_triad.cpp)
target_link_libraries(kdem_stream_triad PRIVATE Kokkos::kokkos)
if(BUILD_TESTING)
  add_test(NAME perf.stream_triad_smoke COMMAND kdem_stream_triad --n 100000 --repeat 2)
  set_tests_properties(perf.stream_triad_smoke PROPERTIES
    LABELS perf TIMEOUT 60
    PASS_REGULAR_EXPRESSION "\"benchmark\":\"kdem_stream_triad\",\"elements\":100000,.*\"best_GB_per_s\":[0-9.]*[1-9]"
    ENVIRONMENT "OMP_NUM_THREADS=1;OMP_PROC_BIND=false")
endif()

# Strong scaling over MPI ranks x threads (docs/performance.md "MPI"): one point per
# mpiexec run; perf/strong_scaling.py runs the 1x1, 1x2, 2x1 grid and computes efficiencies.
add_executable(kdem_strong_scaling strong_scaling.cpp dense_scene.cpp lammps_data.cpp)
target_link_libraries(kdem_strong_scaling PRIVATE kdem::core kdem::contact)
if(BUILD_TESTING AND KDEM_ENABLE_MPI)
  # Smoke test: a 12^3 lattice, 2 + 10 steps on 2 ranks; the JSON must show ghosts from the
  # other rank and a comm share.
  add_test(NAME perf.strong_scaling_smoke
    COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 $<TARGET_FILE:kdem_strong_scaling> --lattice 12 --warm 2 --steps 10)
  set_tests_properties(perf.strong_scaling_smoke PROPERTIES
    LABELS "perf;mpi" TIMEOUT 120 PROCESSORS 2
    PASS_REGULAR_EXPRESSION "\"N\":1728,\"ranks\":2,.*\"comm\":\\{\"seconds_max\":[0-9.e-]+.*\"ghosts_from_other_ranks_mean\":[1-9]"
    ENVIRONMENT "OMP_NUM_THREADS=1;OMP_PROC_BIND=false;OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1")
endif()
