# The kdem command (build/drivers/kdem): kdem run | check | --help | --version.
add_executable(kdem kdem.cpp voronoi_tool.cpp)  # voronoi_tool: membrane engineer
target_link_libraries(kdem PRIVATE kdem::kdem)
