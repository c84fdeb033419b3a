#include "io/grain_sources.hpp"
#include "io/input_limits.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <numeric>
#include <random>
#include <sstream>
#include <unordered_map>

#include "core/error.hpp"
#include "core/math.hpp"
#include "io/number_format.hpp"
#include "io/portable_rng.hpp"

namespace kdem {

namespace {

using Rng = PortableRng;  // io/portable_rng.hpp

std::string num(double v) { return format_double(v); }
std::string short_num(double v) {  // 3 significant digits, for ratios in messages
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// HostCellGrid

HostCellGrid::HostCellGrid(const std::array<real, 3>& lo, const std::array<real, 3>& hi,
                           const std::array<bool, 3>& periodic, real cell_size, std::size_t expected_points)
    : lo_(lo), periodic_(periodic) {
  // Cap the number of cells (a huge box with few small grains) at ~max(8 N, 1e6): larger
  // cells stay correct, only slower.
  const double cap = std::max(8.0 * static_cast<double>(expected_points), 1.0e6);
  real cs = cell_size > 0 ? cell_size : 1;
  for (int pass = 0; pass < 64; ++pass) {
    double total = 1;
    for (int d = 0; d < 3; ++d) {
      len_[d] = hi[d] - lo[d];
      n_[d] = std::max(1, static_cast<int>(std::floor(len_[d] / cs)));
      total *= n_[d];
    }
    if (total <= cap) break;
    cs *= 1.5;
  }
  for (int d = 0; d < 3; ++d) width_[d] = len_[d] / n_[d];
  head_.assign(static_cast<std::size_t>(n_[0]) * n_[1] * n_[2], -1);
}

int HostCellGrid::cell_of(int d, real v) const {
  int c = static_cast<int>(std::floor((v - lo_[d]) / width_[d]));
  if (periodic_[d]) {
    c %= n_[d];
    if (c < 0) c += n_[d];
  } else {
    c = std::min(std::max(c, 0), n_[d] - 1);
  }
  return c;
}

real HostCellGrid::delta(int d, real a, real b) const {
  real r = a - b;
  if (periodic_[d]) r -= len_[d] * std::round(r / len_[d]);
  return r;
}

void HostCellGrid::insert(int id, real x, real y, real z) {
  const std::size_t c = (static_cast<std::size_t>(cell_of(2, z)) * n_[1] + cell_of(1, y)) * n_[0] + cell_of(0, x);
  if (static_cast<std::size_t>(id) >= next_.size()) next_.resize(static_cast<std::size_t>(id) + 1, -1);
  next_[id] = head_[c];
  head_[c] = id;
}

void HostCellGrid::for_near(real x, real y, real z, const std::function<bool(int)>& f) const {
  const int c0[3] = {cell_of(0, x), cell_of(1, y), cell_of(2, z)};
  int cells[3][3];
  int count[3];
  for (int d = 0; d < 3; ++d) {
    count[d] = 0;
    for (int o = -1; o <= 1; ++o) {
      int c = c0[d] + o;
      if (periodic_[d]) {
        c = ((c % n_[d]) + n_[d]) % n_[d];
      } else if (c < 0 || c >= n_[d]) {
        continue;
      }
      bool seen = false;  // fewer than 3 cells along a periodic axis: visit each once
      for (int k = 0; k < count[d]; ++k) seen = seen || cells[d][k] == c;
      if (!seen) cells[d][count[d]++] = c;
    }
  }
  for (int a = 0; a < count[2]; ++a)
    for (int b = 0; b < count[1]; ++b)
      for (int e = 0; e < count[0]; ++e) {
        const std::size_t c = (static_cast<std::size_t>(cells[2][a]) * n_[1] + cells[1][b]) * n_[0] + cells[0][e];
        for (int id = head_[c]; id >= 0; id = next_[id])
          if (!f(id)) return;
      }
}

// ---------------------------------------------------------------------------------------------
// Generator

namespace {

// The spec's count and memory checked (InputError naming what is wrong).
void check_count(const GenerateSpec& spec) {
  if (spec.count <= 0) throw InputError("count must be positive, got " + std::to_string(spec.count));
  if (spec.count > 500000000L) throw InputError("count " + std::to_string(spec.count) + " is too large");
  // The grains, then their simulation state: both must fit before the first is made.
  check_memory(static_cast<double>(spec.count) * (grain_set_bytes_per_grain + state_bytes_per_grain),
               "count = " + std::to_string(spec.count) + ": the grains and their simulation state");
}

// The spec's radii and region checked (InputError naming what is wrong); returns the axes along
// which placement wraps (the region spans a periodic axis).
std::array<bool, 3> checked_wrap(const GenerateSpec& spec, const DomainSettings& domain) {
  const RadiusSpec& rs = spec.radius;
  if (!(rs.min > 0) || !(rs.max >= rs.min) || !std::isfinite(rs.max))
    throw InputError("radius range must satisfy 0 < min <= max, got min = " + num(rs.min) + ", max = " + num(rs.max));
  std::array<bool, 3> wrap{};  // placement wraps along axes where the region spans a periodic axis
  for (int d = 0; d < 3; ++d) {
    if (!(spec.hi[d] > spec.lo[d])) throw InputError("region is empty along axis " + std::string(1, "xyz"[d]));
    if (spec.lo[d] < domain.lo[d] || spec.hi[d] > domain.hi[d])
      throw InputError("region [" + num(spec.lo[d]) + ", " + num(spec.hi[d]) + "] along " + std::string(1, "xyz"[d]) +
                       " is not inside the box [" + num(domain.lo[d]) + ", " + num(domain.hi[d]) + "]");
    wrap[d] = domain.periodic[d] && spec.lo[d] == domain.lo[d] && spec.hi[d] == domain.hi[d];
    if (!wrap[d] && spec.hi[d] - spec.lo[d] < 2 * rs.min)
      throw InputError("region is thinner than a grain along axis " + std::string(1, "xyz"[d]));
  }
  return wrap;
}

// Placement of generated grains without overlap: a cell grid of the placed ones.
struct Placer {
  const GenerateSpec& spec;
  std::array<bool, 3> wrap;
  GrainSet& g;
  real rmax;
  HostCellGrid grid;
  real touch;  // lattice sites at exactly one diameter touch: accept a round-off overlap (1e-9 relative)
  real slack;  // bounded axes: the whole grain inside the region (lattice sites: up to round-off)
  Placer(const GenerateSpec& s, const std::array<bool, 3>& w, GrainSet& grains)
      : spec(s),
        wrap(w),
        g(grains),
        rmax(s.radius.max),
        grid(s.lo, s.hi, w, 2 * s.radius.max, grains.radius.size()),
        touch(s.method == GenerateSpec::Method::lattice ? 1 - 1e-9 : 1),
        slack(s.method == GenerateSpec::Method::lattice ? 1e-9 * 2 * s.radius.max : 0) {}
  // No placed grain overlaps a grain of radius r at (x, y, z).
  bool fits(real x, real y, real z, real r) {
    bool ok = true;
    grid.for_near(x, y, z, [&](int j) {
      const real dx = grid.delta(0, x, g.x[j]), dy = grid.delta(1, y, g.y[j]), dz = grid.delta(2, z, g.z[j]);
      const real s = (r + g.radius[j]) * touch;
      if (dx * dx + dy * dy + dz * dz < s * s) {
        ok = false;
        return false;
      }
      return true;
    });
    return ok;
  }
  bool inside(int d, real v, real r) const {
    return wrap[d] ? (v >= spec.lo[d] && v < spec.hi[d]) : (v >= spec.lo[d] + r - slack && v <= spec.hi[d] - r + slack);
  }
  void place(std::size_t i, const real* p) {
    g.x[i] = p[0];
    g.y[i] = p[1];
    g.z[i] = p[2];
    grid.insert(static_cast<int>(i), p[0], p[1], p[2]);
  }
  // Solid fraction of the first `upto` grains of `order` in the region.
  double solid_fraction(std::size_t upto, const std::vector<std::size_t>& order) const {
    const double region_volume = (spec.hi[0] - spec.lo[0]) * (spec.hi[1] - spec.lo[1]) * (spec.hi[2] - spec.lo[2]);
    double v = 0;
    for (std::size_t k = 0; k < upto; ++k) v += std::pow(g.radius[order[k]], 3);
    return v * 4.0 / 3.0 * math::pi / region_volume;
  }
};

// Random loose placement, largest grains first (stable, so ties keep tag order): each grain at
// the first of max_attempts uniform positions where it fits.
void place_random_loose(Placer& pl, Rng& rng) {
  const GenerateSpec& spec = pl.spec;
  const auto& wrap = pl.wrap;
  const GrainSet& g = pl.g;
  const std::size_t n = g.radius.size();
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  // Largest grains first (they are the hardest to fit); stable, so ties keep tag order.
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return g.radius[a] > g.radius[b]; });
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = order[k];
    const real r = g.radius[i];
    bool placed = false;
    for (int attempt = 0; attempt < spec.max_attempts && !placed; ++attempt) {
      real p[3];
      for (int d = 0; d < 3; ++d)
        p[d] = wrap[d] ? rng.uniform(spec.lo[d], spec.hi[d]) : rng.uniform(spec.lo[d] + r, spec.hi[d] - r);
      if (pl.fits(p[0], p[1], p[2], r)) {
        pl.place(i, p);
        placed = true;
      }
    }
    if (!placed) {
      std::vector<std::size_t> all(order);
      const double want = pl.solid_fraction(n, all);
      const double got = pl.solid_fraction(k, all);
      throw InputError("random-loose placement fitted only " + std::to_string(k) + " of " + std::to_string(n) +
                       " grains (solid fraction " + num(std::round(got * 1000) / 1000) + " of the requested " +
                       num(std::round(want * 1000) / 1000) + ") after " + std::to_string(spec.max_attempts) +
                       " attempts for the next grain; random loose packing stops near 0.3-0.35: use a larger "
                       "region, fewer or smaller grains, or method = \"lattice\"");
    }
  }
}

// Lattice placement (simple cubic or hcp) in tag order; a site where the grain does not fit is
// skipped.
void place_lattice(Placer& pl) {
  const GenerateSpec& spec = pl.spec;
  const auto& wrap = pl.wrap;
  const GrainSet& g = pl.g;
  const std::size_t n = g.radius.size();
  const real rmax = pl.rmax;
  const real a = spec.spacing > 0 ? spec.spacing : 2 * rmax;
  if (a < 2 * rmax) throw InputError("lattice spacing " + num(a) + " is below the largest diameter " + num(2 * rmax));
  // Lattice basis: simple cubic, or hcp (ABAB layers of hexagonal rows).
  const bool hcp = spec.lattice == GenerateSpec::Lattice::hcp;
  const real dx = a, dy = hcp ? a * std::sqrt(3.0) / 2 : a, dz = hcp ? a * std::sqrt(2.0 / 3.0) : a;
  // Start half a spacing (wrapping axes) or one max radius (bounded axes) in from the face.
  real start[3], step[3] = {dx, dy, dz};
  long count_axis[3];
  for (int d = 0; d < 3; ++d) {
    const real len = spec.hi[d] - spec.lo[d];
    if (wrap[d]) {
      // Fit a whole number of spacings into the period so that images keep their distance.
      count_axis[d] = std::max(1L, static_cast<long>(std::floor(len / step[d] + 1e-9)));
      step[d] = len / count_axis[d];
      start[d] = spec.lo[d] + 0.5 * step[d];
    } else {
      start[d] = spec.lo[d] + rmax;
      count_axis[d] = static_cast<long>(std::floor((len - 2 * rmax) / step[d] + 1e-9)) + 1;
    }
  }
  std::size_t placed = 0;
  for (long kz = 0; kz < count_axis[2] && placed < n; ++kz)
    for (long ky = 0; ky < count_axis[1] && placed < n; ++ky)
      for (long kx = 0; kx < count_axis[0] && placed < n; ++kx) {
        real p[3] = {start[0] + kx * step[0], start[1] + ky * step[1], start[2] + kz * step[2]};
        if (hcp) {
          p[0] += (ky % 2) * 0.5 * step[0] + (kz % 2) * 0.5 * step[0];
          p[1] += (kz % 2) * step[1] / 3.0;
        }
        const std::size_t i = placed;
        const real r = g.radius[i];
        bool ok = true;
        for (int d = 0; d < 3; ++d) {
          if (wrap[d] && p[d] >= spec.hi[d]) p[d] -= (spec.hi[d] - spec.lo[d]);
          ok = ok && pl.inside(d, p[d], r);
        }
        // Offsets of hcp rows can bring images too close: check against placed grains.
        if (!ok || !pl.fits(p[0], p[1], p[2], r)) continue;
        pl.place(i, p);
        ++placed;
      }
  if (placed < n)
    throw InputError(std::string(hcp ? "hcp" : "simple cubic") + " lattice with spacing " + num(a) + " holds only " +
                     std::to_string(placed) + " of the " + std::to_string(n) +
                     " grains in the region: use a larger region, fewer or smaller grains");
}

// Velocities for velocity_rms > 0: Gaussian components, zero total momentum (grain mass ~ r^3),
// scaled to the requested rms speed.
void assign_velocities(const GenerateSpec& spec, GrainSet& g, Rng& rng) {
  const std::size_t n = g.radius.size();
  double p[3] = {0, 0, 0}, mtot = 0;
  for (std::size_t i = 0; i < n; ++i) {
    g.vx[i] = rng.normal();
    g.vy[i] = rng.normal();
    g.vz[i] = rng.normal();
    const double m = std::pow(g.radius[i], 3);
    p[0] += m * g.vx[i];
    p[1] += m * g.vy[i];
    p[2] += m * g.vz[i];
    mtot += m;
  }
  double s2 = 0;
  for (std::size_t i = 0; i < n; ++i) {
    g.vx[i] -= p[0] / mtot;
    g.vy[i] -= p[1] / mtot;
    g.vz[i] -= p[2] / mtot;
    s2 += g.vx[i] * g.vx[i] + g.vy[i] * g.vy[i] + g.vz[i] * g.vz[i];
  }
  const double scale = s2 > 0 ? spec.velocity_rms / std::sqrt(s2 / static_cast<double>(n)) : 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    g.vx[i] *= scale;
    g.vy[i] *= scale;
    g.vz[i] *= scale;
  }
}

// Radii in tag order, the first draws of the generator. A size distribution sets the range of
// `rs` to that of the drawn radii (the placement's cell size and lattice spacing use it).
void draw_radii(RadiusSpec& rs, GrainSet& g, Rng& rng) {
  const std::size_t n = g.radius.size();
  if (rs.kind == RadiusSpec::Kind::constant || rs.kind == RadiusSpec::Kind::uniform) {
    for (std::size_t i = 0; i < n; ++i)
      g.radius[i] = rs.kind == RadiusSpec::Kind::constant ? rs.min : rng.uniform(rs.min, rs.max);
    return;
  }
  const std::vector<real> d = rs.kind == RadiusSpec::Kind::sieve ? draw_sieve_diameters(rs.sieve, n, rng)
                                                                 : draw_lognormal_diameters(rs.lognormal, n, rng);
  rs.min = rs.max = d[0] / 2;
  for (std::size_t i = 0; i < n; ++i) {
    g.radius[i] = d[i] / 2;
    rs.min = std::min(rs.min, g.radius[i]);
    rs.max = std::max(rs.max, g.radius[i]);
  }
}

}  // namespace

GrainSet generate_grains(const GenerateSpec& spec, const DomainSettings& domain) {
  check_count(spec);
  const std::size_t n = static_cast<std::size_t>(spec.count);
  Rng rng(spec.seed);
  GrainSet g;
  g.resize(n);
  GenerateSpec s = spec;  // the radius range of the drawn radii
  draw_radii(s.radius, g, rng);
  const std::array<bool, 3> wrap = checked_wrap(s, domain);
  for (std::size_t i = 0; i < n; ++i) {
    g.tag[i] = static_cast<tag_t>(i);
    g.material[i] = s.material;
  }
  Placer placer(s, wrap, g);
  if (s.method == GenerateSpec::Method::random_loose)
    place_random_loose(placer, rng);
  else
    place_lattice(placer);
  if (s.velocity_rms > 0) assign_velocities(s, g, rng);
  return g;
}

// ---------------------------------------------------------------------------------------------
// CSV

namespace {

std::string trim(const std::string& s) {
  std::size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  std::string r = s.substr(a, b - a);
  if (r.size() >= 2 && r.front() == '"' && r.back() == '"') r = r.substr(1, r.size() - 2);
  return r;
}

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false;
  for (char c : line) {
    if (c == '"') quoted = !quoted;
    if (c == ',' && !quoted) {
      out.push_back(trim(cur));
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(trim(cur));
  return out;
}

bool parse_real(const std::string& s, double& v) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && errno != ERANGE && std::isfinite(v);
}

bool parse_int(const std::string& s, long long& v) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  v = std::strtoll(s.c_str(), &end, 10);
  return end == s.c_str() + s.size() && errno != ERANGE;
}

}  // namespace

GrainSet read_grain_csv(const std::string& path, const MaterialList& materials, int default_material,
                        std::vector<int>* line_of_grain) {
  refuse_directory(path, "grain file");
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open grain file: " + std::strerror(errno));
  static const std::vector<std::string> known = {"x",  "y",  "z",  "radius", "vx",       "vy",
                                                 "vz", "wx", "wy", "wz",     "material", "tag"};
  std::string line;
  int lineno = 0;
  std::vector<std::string> header;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    // A UTF-8 byte-order mark (what spreadsheets write first) is not part of the header.
    if (lineno == 1 && line.compare(0, 3, "\xEF\xBB\xBF") == 0) line.erase(0, 3);
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    header = split_csv(t);
    break;
  }
  if (header.empty()) throw InputError(path + ": empty grain file: expected a header row (x,y,z,radius,...)");
  std::map<std::string, int> col;
  for (std::size_t c = 0; c < header.size(); ++c) {
    const std::string& h = header[c];
    if (std::find(known.begin(), known.end(), h) == known.end()) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      throw InputError(path + ":" + std::to_string(lineno) + ": unknown column '" + h + "'; allowed: " + list);
    }
    if (col.count(h)) throw InputError(path + ":" + std::to_string(lineno) + ": column '" + h + "' appears twice");
    col[h] = static_cast<int>(c);
  }
  for (const char* req : {"x", "y", "z", "radius"})
    if (!col.count(req))
      throw InputError(path + ":" + std::to_string(lineno) + ": missing required column '" + req +
                       "' (the header must name x, y, z, radius)");
  const bool has_tag = col.count("tag") > 0, has_mat = col.count("material") > 0;

  GrainSet g;
  std::vector<int> lines;
  const char* real_cols[] = {"x", "y", "z", "radius", "vx", "vy", "vz", "wx", "wy", "wz"};
  std::vector<real>* targets[] = {&g.x, &g.y, &g.z, &g.radius, &g.vx, &g.vy, &g.vz, &g.wx, &g.wy, &g.wz};
  long row = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    const auto fields = split_csv(t);
    const std::string at = path + ":" + std::to_string(lineno) + ": ";
    if (fields.size() != header.size())
      throw InputError(at + "expected " + std::to_string(header.size()) + " fields (as the header), got " +
                       std::to_string(fields.size()));
    for (int k = 0; k < 10; ++k) {
      auto it = col.find(real_cols[k]);
      double v = 0;
      if (it != col.end() && !parse_real(fields[it->second], v))
        throw InputError(at + "column '" + real_cols[k] + "': expected a finite number, got '" + fields[it->second] +
                         "'");
      targets[k]->push_back(v);
    }
    int mat = default_material;
    if (has_mat) {
      const std::string& m = fields[col["material"]];
      long long idx = -1;
      if (parse_int(m, idx)) {
        if (idx < 0 || idx >= static_cast<long long>(materials.size()))
          throw InputError(at + "column 'material': index " + m + " is out of range (there are " +
                           std::to_string(materials.size()) + " materials)");
        mat = static_cast<int>(idx);
      } else {
        auto found = std::find_if(materials.begin(), materials.end(), [&](const Material& x) { return x.name == m; });
        if (found == materials.end()) {
          std::string names;
          for (const auto& x : materials) names += (names.empty() ? "" : ", ") + x.name;
          throw InputError(at + "column 'material': no material named '" + m + "' (materials: " + names + ")");
        }
        mat = static_cast<int>(found - materials.begin());
      }
    }
    g.material.push_back(mat);
    tag_t tag = row;
    if (has_tag) {
      long long tv = 0;
      if (!parse_int(fields[col["tag"]], tv) || tv < 0)
        throw InputError(at + "column 'tag': expected a non-negative integer, got '" + fields[col["tag"]] + "'");
      tag = static_cast<tag_t>(tv);
    }
    g.tag.push_back(tag);
    lines.push_back(lineno);
    ++row;
  }
  if (in.bad()) throw InputError(path + ": read error: " + std::strerror(errno));
  if (row == 0) throw InputError(path + ":" + std::to_string(lineno) + ": no grains after the header row");
  if (line_of_grain) *line_of_grain = std::move(lines);
  return g;
}

// ---------------------------------------------------------------------------------------------
// Checks

OverlapReport largest_overlap(const GrainSet& g, const DomainSettings& domain) {
  OverlapReport rep;
  const std::size_t n = g.size();
  if (n < 2) return rep;
  real rmax = 0;
  for (real r : g.radius) rmax = std::max(rmax, r);
  HostCellGrid grid(domain.lo, domain.hi, domain.periodic, 2 * rmax, n);
  for (std::size_t i = 0; i < n; ++i) grid.insert(static_cast<int>(i), g.x[i], g.y[i], g.z[i]);
  for (std::size_t i = 0; i < n; ++i) {
    grid.for_near(g.x[i], g.y[i], g.z[i], [&](int jj) {
      const std::size_t j = static_cast<std::size_t>(jj);
      if (j <= i) return true;
      const real dx = grid.delta(0, g.x[i], g.x[j]), dy = grid.delta(1, g.y[i], g.y[j]),
                 dz = grid.delta(2, g.z[i], g.z[j]);
      const real s = g.radius[i] + g.radius[j];
      const real d2 = dx * dx + dy * dy + dz * dz;
      if (d2 < s * s) {
        const real ov = s - std::sqrt(d2);
        const real ratio = ov / std::min(g.radius[i], g.radius[j]);
        if (!rep.any || ratio > rep.ratio) rep = {true, i, j, ov, ratio};
      }
      return true;
    });
  }
  return rep;
}

void validate_grains(GrainSet& g, const DomainSettings& domain, int n_materials, real max_overlap_ratio,
                     const std::function<std::string(std::size_t)>& where) {
  const std::size_t n = g.size();
  if (n == 0) throw InputError("no grains");
  const char* axis = "xyz";
  std::unordered_map<tag_t, std::size_t> seen;
  seen.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::string gi = "grain " + std::to_string(i) + " (tag " + std::to_string(g.tag[i]) + ")";
    const real r = g.radius[i];
    if (!std::isfinite(r) || r <= 0)
      throw InputError(where(i) + ": " + gi + ": radius must be positive, got " + num(r));
    real* pos[3] = {&g.x[i], &g.y[i], &g.z[i]};
    const real vals[6] = {g.vx[i], g.vy[i], g.vz[i], g.wx[i], g.wy[i], g.wz[i]};
    for (int d = 0; d < 3; ++d) {
      if (!std::isfinite(*pos[d])) throw InputError(where(i) + ": " + gi + ": position is not finite");
      const real lo = domain.lo[d], hi = domain.hi[d], len = hi - lo;
      if (domain.periodic[d]) {
        real v = *pos[d];
        if (v < lo || v >= hi) v -= len * std::floor((v - lo) / len);
        if (v >= hi) v = lo;  // rounding of the floor above
        *pos[d] = v;
      } else if (*pos[d] < lo || *pos[d] > hi) {
        throw InputError(where(i) + ": " + gi + ": centre " + std::string(1, axis[d]) + " = " + num(*pos[d]) +
                         " is outside the box [" + num(lo) + ", " + num(hi) + "] (axis not periodic)");
      }
    }
    for (real v : vals)
      if (!std::isfinite(v)) throw InputError(where(i) + ": " + gi + ": velocity is not finite");
    if (g.material[i] < 0 || g.material[i] >= n_materials)
      throw InputError(where(i) + ": " + gi + ": material index " + std::to_string(g.material[i]) + " out of range");
    if (g.tag[i] < 0) throw InputError(where(i) + ": " + gi + ": tag must be non-negative");
    if (g.tag[i] > max_tag)
      throw InputError(where(i) + ": " + gi + ": tag " + std::to_string(g.tag[i]) + " is above the largest tag " +
                       std::to_string(max_tag) +
                       " (2^32 - 1: contact and bond histories key a pair by 32 bits of each tag)");
    auto ins = seen.emplace(g.tag[i], i);
    if (!ins.second)
      throw InputError(where(i) + ": " + gi + ": tag " + std::to_string(g.tag[i]) + " is already used by grain " +
                       std::to_string(ins.first->second));
  }
  const OverlapReport ov = largest_overlap(g, domain);
  if (ov.any && ov.ratio > max_overlap_ratio)
    throw InputError(where(ov.j) + ": grains " + std::to_string(ov.i) + " (tag " + std::to_string(g.tag[ov.i]) +
                     ") and " + std::to_string(ov.j) + " (tag " + std::to_string(g.tag[ov.j]) + ") overlap by " +
                     num(ov.overlap) + " = " + short_num(ov.ratio) + " x the smaller radius (limit " +
                     num(max_overlap_ratio) + "): check units and duplicate rows");
}

}  // namespace kdem
