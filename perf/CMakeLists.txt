# Benchmarks (owned by the performance work). Empty for now.

# Error against run time of Hertzian impacts (contact laws; issue 3). Plot with
# perf/plot_error_vs_runtime.py; results in docs/verification.md.
add_executable(error_vs_runtime error_vs_runtime.cpp)
target_link_libraries(error_vs_runtime PRIVATE kdem::kdem)
target_include_directories(error_vs_runtime PRIVATE ${PROJECT_SOURCE_DIR}/tests/verification)
