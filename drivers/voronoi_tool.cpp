// kdem voronoi GRAINS.csv [--container x0,x1,y0,y1,z0,z1] [--out cells.csv] [--threads N]
//
// Radical (Laguerre) Voronoi cells of a grain file (the scene reader's CSV format, io/
// grain_sources.hpp: header x,y,z,radius[,tag,...]) inside a container box (default: the
// bounding box of the grain spheres), computed on the device by boundary/laguerre_tessellation.
// Writes one row per grain: tag, x, y, z, radius, volume, faces, surface_area, boundary (1 when
// the cell touches the container), sides (bit mask xlo=1 xhi=2 ylo=4 yhi=8 zlo=16 zhi=32) and
// solid_fraction = sphere volume / cell volume (the local packing fraction; exact for
// non-overlapping spheres, whose spheres lie inside their power cells; 0 for an empty cell).
// Exit status: 0 success, 2 bad input or usage, 3 numerical failure.
#include "drivers/voronoi_tool.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "boundary/laguerre_tessellation.hpp"
#include "core/error.hpp"
#include "core/math.hpp"
#include "io/grain_sources.hpp"
#include "io/number_format.hpp"

namespace kdem {

namespace {

const char* voronoi_usage =
    "usage: kdem voronoi GRAINS.csv [--container x0,x1,y0,y1,z0,z1] [--out cells.csv] [--threads N]\n"
    "  Radical (Laguerre) Voronoi cell of every grain in a container box (default: the bounding\n"
    "  box of the grain spheres). Output columns: tag,x,y,z,radius,volume,faces,surface_area,\n"
    "  boundary,sides,solid_fraction (default output: cells.csv in the current directory).\n";

struct VoronoiOptions {
  std::string grains, out = "cells.csv";
  bool has_container = false;
  std::array<real, 6> container{};
  int threads = 0;
};

VoronoiOptions parse(int argc, char** argv) {
  VoronoiOptions o;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    auto value = [&](const char* name) -> std::string {
      const std::string key = std::string(name) + "=";
      if (a.rfind(key, 0) == 0) return a.substr(key.size());
      if (k + 1 >= argc) throw InputError(std::string(name) + ": missing value");
      return argv[++k];
    };
    if (a == "--container" || a.rfind("--container=", 0) == 0) {
      const std::string v = value("--container");
      std::stringstream ss(v);
      std::string item;
      int n = 0;
      while (std::getline(ss, item, ',')) {
        if (n >= 6) throw InputError("--container " + v + ": expected 6 numbers x0,x1,y0,y1,z0,z1");
        try {
          std::size_t used = 0;
          o.container[n] = std::stod(item, &used);
          if (used != item.size()) throw std::invalid_argument(item);
        } catch (const std::exception&) {
          throw InputError("--container " + v + ": '" + item + "' is not a number");
        }
        ++n;
      }
      if (n != 6) throw InputError("--container " + v + ": expected 6 numbers x0,x1,y0,y1,z0,z1");
      for (int d = 0; d < 3; ++d)
        if (!(o.container[2 * d + 1] > o.container[2 * d]))
          throw InputError("--container " + v + ": each axis needs lo < hi");
      o.has_container = true;
    } else if (a == "--out" || a.rfind("--out=", 0) == 0) {
      o.out = value("--out");
    } else if (a == "--threads" || a.rfind("--threads=", 0) == 0) {
      const std::string v = value("--threads");
      try {
        o.threads = std::stoi(v);
      } catch (const std::exception&) {
        throw InputError("--threads " + v + ": expected a positive integer");
      }
      if (o.threads < 1) throw InputError("--threads " + v + ": expected a positive integer");
    } else if (!a.empty() && a[0] == '-') {
      throw InputError("unknown option '" + a + "'");
    } else if (o.grains.empty()) {
      o.grains = a;
    } else {
      throw InputError("more than one grain file ('" + o.grains + "', '" + a + "')");
    }
  }
  if (o.grains.empty()) throw InputError("missing the grain file (GRAINS.csv)");
  return o;
}

// A material list holding every name of the file's material column (plus enough unnamed entries
// for numeric indices), so that read_grain_csv accepts the file whatever its materials.
MaterialList materials_named_in(const std::string& path) {
  MaterialList mats(1024);
  std::ifstream f(path);
  std::string line;
  int col = -1;
  bool header = false;
  std::vector<std::string> names;
  while (std::getline(f, line)) {
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::vector<std::string> fields;
    std::stringstream ss(line);
    for (std::string item; std::getline(ss, item, ',');) {
      const auto a = item.find_first_not_of(" \t\r"), b = item.find_last_not_of(" \t\r");
      fields.push_back(a == std::string::npos ? std::string() : item.substr(a, b - a + 1));
    }
    if (!header) {
      header = true;
      for (std::size_t k = 0; k < fields.size(); ++k)
        if (fields[k] == "material") col = static_cast<int>(k);
      if (col < 0) break;
      continue;
    }
    if (col < static_cast<int>(fields.size())) {
      const std::string& m = fields[col];
      if (!m.empty() && !std::all_of(m.begin(), m.end(), [](char c) { return c >= '0' && c <= '9'; }) &&
          std::find(names.begin(), names.end(), m) == names.end())
        names.push_back(m);
    }
  }
  for (std::size_t k = 0; k < names.size() && k < mats.size(); ++k) mats[k].name = names[k];
  return mats;
}

int run(const VoronoiOptions& o, const GrainSet& g) {
  const int n = static_cast<int>(g.size());
  TessellationInput in;
  in.x = VecView("kdem::voronoi::x", n);
  in.radius = RealView("kdem::voronoi::radius", n);
  {
    auto hx = Kokkos::create_mirror_view(in.x);
    auto hr = Kokkos::create_mirror_view(in.radius);
    for (int i = 0; i < n; ++i) {
      hx(i, 0) = g.x[i];
      hx(i, 1) = g.y[i];
      hx(i, 2) = g.z[i];
      hr(i) = g.radius[i];
    }
    Kokkos::deep_copy(in.x, hx);
    Kokkos::deep_copy(in.radius, hr);
  }
  in.n_points = in.n_cells = n;
  if (o.has_container) {
    for (int d = 0; d < 3; ++d) {
      in.lo[d] = o.container[2 * d];
      in.hi[d] = o.container[2 * d + 1];
    }
  } else {
    for (int d = 0; d < 3; ++d) {
      in.lo[d] = 1e300;
      in.hi[d] = -1e300;
    }
    for (int i = 0; i < n; ++i) {
      const real c[3] = {g.x[i], g.y[i], g.z[i]};
      for (int d = 0; d < 3; ++d) {
        in.lo[d] = std::min(in.lo[d], c[d] - g.radius[i]);
        in.hi[d] = std::max(in.hi[d], c[d] + g.radius[i]);
      }
    }
  }
  int outside = 0;
  for (int i = 0; i < n; ++i) {
    const real c[3] = {g.x[i], g.y[i], g.z[i]};
    for (int d = 0; d < 3; ++d)
      if (c[d] < in.lo[d] || c[d] > in.hi[d]) {
        ++outside;
        break;
      }
  }
  LaguerreTessellator tess;
  Tessellation t;
  Kokkos::Timer timer;
  tess.compute(in, TessellationOptions{}, t);
  Kokkos::fence();
  const double seconds = timer.seconds();
  auto vol = Kokkos::create_mirror_view_and_copy(HostSpace(), t.volume);
  auto area = Kokkos::create_mirror_view_and_copy(HostSpace(), t.area);
  auto nf = Kokkos::create_mirror_view_and_copy(HostSpace(), t.n_faces);
  auto sides = Kokkos::create_mirror_view_and_copy(HostSpace(), t.sides);

  // Written to a temporary name and renamed when complete (as every kdem output).
  const std::string tmp = o.out + ".tmp";
  {
    std::ofstream f(tmp);
    if (!f) throw InputError("--out " + o.out + ": cannot write " + tmp);
    f << "tag,x,y,z,radius,volume,faces,surface_area,boundary,sides,solid_fraction\n";
    double total = 0;
    for (int i = 0; i < n; ++i) {
      const real r = g.radius[i];
      const real sphere = 4.0 / 3.0 * math::pi * r * r * r;
      total += vol(i);
      f << g.tag[i] << ',' << format_double(g.x[i]) << ',' << format_double(g.y[i]) << ',' << format_double(g.z[i])
        << ',' << format_double(r) << ',' << format_double(vol(i)) << ',' << nf(i) << ',' << format_double(area(i))
        << ',' << (sides(i) != 0 ? 1 : 0) << ',' << sides(i) << ',' << format_double(vol(i) > 0 ? sphere / vol(i) : 0.0)
        << '\n';
    }
    if (!f) throw InputError("--out " + o.out + ": write failed");
    const double box = (in.hi[0] - in.lo[0]) * (in.hi[1] - in.lo[1]) * (in.hi[2] - in.lo[2]);
    std::printf(
        "kdem voronoi: %d grains in [%g, %g] x [%g, %g] x [%g, %g]: %.3g s (%.3g us per cell), "
        "cell volumes sum to %.15g of the container, %d empty cells, %d cells retried with larger "
        "buffers%s\n",
        n, in.lo[0], in.hi[0], in.lo[1], in.hi[1], in.lo[2], in.hi[2], seconds, 1e6 * seconds / std::max(n, 1),
        total / box, t.empty, t.cells_large + t.cells_huge,
        outside ? (", " + std::to_string(outside) + " grain centres outside the container").c_str() : "");
  }
  if (std::rename(tmp.c_str(), o.out.c_str()) != 0) throw InputError("--out " + o.out + ": cannot rename " + tmp);
  std::printf("kdem voronoi: wrote %s\n", o.out.c_str());
  return 0;
}

}  // namespace

int voronoi_main(int argc, char** argv) {
  VoronoiOptions o;
  GrainSet g;
  try {
    for (int k = 1; k < argc; ++k)
      if (std::string(argv[k]) == "--help" || std::string(argv[k]) == "-h") {
        std::fputs(voronoi_usage, stdout);
        return 0;
      }
    o = parse(argc, argv);
    // Materials do not matter here: accept whatever names (or indices) the material column holds.
    MaterialList mats = materials_named_in(o.grains);
    g = read_grain_csv(o.grains, mats, 0);
    if (g.size() == 0) throw InputError(o.grains + ": no grains");
    for (std::size_t i = 0; i < g.size(); ++i)
      if (!(g.radius[i] > 0) || !std::isfinite(g.x[i]) || !std::isfinite(g.y[i]) || !std::isfinite(g.z[i]))
        throw InputError(o.grains + ": grain " + std::to_string(g.tag[i]) + ": needs a finite position and radius > 0");
  } catch (const InputError& e) {
    std::fprintf(stderr, "kdem voronoi: error: %s\n%s", e.what(), voronoi_usage);
    return InputError::exit_code;
  }
  if (!std::getenv("OMP_PROC_BIND")) setenv("OMP_PROC_BIND", "false", 0);  // as kdem run: no binding
  std::vector<std::string> kargs = {argv[0]};
  if (o.threads > 0) {
#if KOKKOS_VERSION >= 40000
    kargs.push_back("--kokkos-num-threads=" + std::to_string(o.threads));
#else
    kargs.push_back("--kokkos-threads=" + std::to_string(o.threads));
#endif
  }
  std::vector<char*> kargv;
  for (auto& s : kargs) kargv.push_back(s.data());
  kargv.push_back(nullptr);
  int kargc = static_cast<int>(kargs.size());
  int rc = 0;
  Kokkos::initialize(kargc, kargv.data());
  try {
    rc = run(o, g);
  } catch (const InputError& e) {
    std::fprintf(stderr, "kdem voronoi: error: %s\n", e.what());
    rc = InputError::exit_code;
  } catch (const NumericalError& e) {
    std::fprintf(stderr, "kdem voronoi: error: %s\n", e.what());
    rc = NumericalError::exit_code;
  }
  Kokkos::finalize();
  return rc;
}

}  // namespace kdem
