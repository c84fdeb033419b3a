#pragma once
// Where grains come from, besides explicit lists: a seeded generator (random-loose or lattice
// packing in a region) and CSV files; plus the checks every grain set must pass.
// Functions here throw InputError with a message that names the problem; the scene reader
// prefixes the scene location (file:line:col and key).
#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "contact/material.hpp"
#include "core/domain.hpp"
#include "core/particles.hpp"
#include "io/size_distribution.hpp"

namespace kdem {

// Radii of generated grains: constant, uniform in [min, max], or drawn from a grain size
// distribution of the diameters (io/size_distribution.hpp). For sieve and lognormal, min and max
// are half the smallest and largest possible diameter (max = 0: an untruncated log-normal, the
// generator uses the drawn radii's range).
struct RadiusSpec {
  enum class Kind { constant, uniform, sieve, lognormal } kind = Kind::constant;
  real min = 0, max = 0;  // constant: min == max
  SieveCurve sieve;
  LogNormalSpec lognormal;
};

struct GenerateSpec {
  enum class Method { random_loose, lattice };
  enum class Lattice { simple_cubic, hcp };
  long count = 0;
  RadiusSpec radius;
  std::array<real, 3> lo{0, 0, 0}, hi{0, 0, 0};  // region (inside the domain box)
  Method method = Method::random_loose;
  Lattice lattice = Lattice::simple_cubic;
  real spacing = 0;         // lattice: centre distance (0 = 2 x max radius)
  real velocity_rms = 0;    // random velocities (zero total momentum), rms speed in m/s
  int max_attempts = 1000;  // random-loose: tries per grain before giving up
  std::uint64_t seed = 42;
  int material = 0;
};

// Deterministic for a given spec and domain on every platform (own RNG transforms on top of
// std::mt19937_64, whose output the standard fixes). Grains never overlap, including across
// periodic faces when the region spans a periodic axis. Tags 0..count-1.
GrainSet generate_grains(const GenerateSpec& spec, const DomainSettings& domain);

// CSV grains: a header row naming the columns (any order): x,y,z,radius required;
// vx,vy,vz,wx,wy,wz,material,tag optional. '#' lines and blank lines are skipped.
// material: a name from `materials` or a 0-based index; default `default_material`.
// tag: default the 0-based row index. `line_of_grain` (optional) receives each grain's line.
// Errors: "PATH:LINE: column 'radius': ..." etc.
GrainSet read_grain_csv(const std::string& path, const MaterialList& materials, int default_material,
                        std::vector<int>* line_of_grain = nullptr);

// The largest overlap between two grains (minimum image on periodic axes).
struct OverlapReport {
  bool any = false;
  std::size_t i = 0, j = 0;
  real overlap = 0;  // R_i + R_j - distance
  real ratio = 0;    // overlap / min(R_i, R_j)
};
OverlapReport largest_overlap(const GrainSet& g, const DomainSettings& domain);

// The largest grain tag: pair keys (core/pair_state.hpp make_pair_key) keep 32 bits of each tag,
// so validate_grains refuses tags above 2^32 - 1 (two such tags could share a key and swap
// contact or bond histories).
constexpr tag_t max_tag = 4294967295;

// Checks for any grain set: finite values, radius > 0, centres inside the box on
// non-periodic axes (wrapped into the box on periodic ones), unique non-negative tags,
// valid material indices, no overlap beyond max_overlap_ratio x the smaller radius.
// `where(i)` names grain i's source ("grains.csv:12", "grains.radii[3] (scene.toml:20:1)").
void validate_grains(GrainSet& g, const DomainSettings& domain, int n_materials, real max_overlap_ratio,
                     const std::function<std::string(std::size_t)>& where);

// A host cell grid for neighbour queries on host-side grain sets (generation, validation).
class HostCellGrid {
 public:
  HostCellGrid(const std::array<real, 3>& lo, const std::array<real, 3>& hi, const std::array<bool, 3>& periodic,
               real cell_size, std::size_t expected_points);
  void insert(int id, real x, real y, real z);
  // Calls f(id) for every inserted point in the 27 cells around (x, y, z) (each once).
  void for_near(real x, real y, real z, const std::function<bool(int)>& f) const;  // f returns false to stop
  // Minimum-image displacement along axis d.
  real delta(int d, real a, real b) const;

 private:
  int cell_of(int d, real v) const;
  std::array<real, 3> lo_, len_, width_;
  std::array<bool, 3> periodic_;
  std::array<int, 3> n_;
  std::vector<int> head_, next_;
};

}  // namespace kdem
