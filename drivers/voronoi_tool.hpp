#pragma once
// `kdem voronoi`: radical Voronoi cells of a grain file (drivers/voronoi_tool.cpp).
namespace kdem {
// argv[0] is "voronoi"; initialises and finalises Kokkos itself. Returns the exit status.
int voronoi_main(int argc, char** argv);
}  // namespace kdem
