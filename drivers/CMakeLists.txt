# The kdem command (build/drivers/kdem): kdem run | check | --help | --version.
add_executable(kdem kdem.cpp thread_choice.cpp voronoi_tool.cpp)
target_link_libraries(kdem PRIVATE kdem::kdem)
