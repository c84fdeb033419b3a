#include "perf/lammps_data.hpp"

#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <unordered_map>

#include "core/error.hpp"

namespace kdem::perf {

namespace {

std::string trim_comment(const std::string& line) {
  const auto hash = line.find('#');
  std::string s = hash == std::string::npos ? line : line.substr(0, hash);
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

// Whitespace-separated numbers of one line; false when a token is not a number.
bool parse_numbers(const std::string& s, std::vector<double>& out) {
  out.clear();
  const char* p = s.c_str();
  while (*p) {
    while (*p == ' ' || *p == '\t') ++p;
    if (!*p) break;
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(p, &end);
    if (end == p || errno == ERANGE) return false;
    out.push_back(v);
    p = end;
  }
  return true;
}

bool is_section_name(const std::string& s) {
  static const char* names[] = {"Atoms",      "Velocities", "Masses",      "Bonds",         "Angles",
                                "Dihedrals",  "Impropers",  "Pair Coeffs", "PairIJ Coeffs", "Bond Coeffs",
                                "Ellipsoids", "Lines",      "Triangles",   "Bodies"};
  for (const char* n : names)
    if (s == n) return true;
  return false;
}

}  // namespace

LammpsData read_lammps_data(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open LAMMPS data file");
  auto fail = [&](long line, const std::string& what) -> InputError {
    std::ostringstream m;
    m << path << ":" << line << ": " << what;
    return InputError(m.str());
  };

  LammpsData d;
  long n_atoms = -1;
  bool have_box[3] = {false, false, false};
  std::string line, section;
  long lineno = 0;
  std::vector<double> num;
  std::unordered_map<long, std::size_t> index_of_id;  // LAMMPS id -> grain index
  long atoms_read = 0, velocities_read = 0;
  std::getline(in, line);  // first line: title, always skipped
  ++lineno;
  while (std::getline(in, line)) {
    ++lineno;
    const std::string s = trim_comment(line);
    if (s.empty()) continue;
    if (is_section_name(s)) {
      section = s;
      if (section == "Atoms") {
        if (n_atoms < 0) throw fail(lineno, "Atoms section before the 'N atoms' header line");
        d.grains.resize(static_cast<std::size_t>(n_atoms));
        d.density.assign(static_cast<std::size_t>(n_atoms), 0.0);
        index_of_id.reserve(static_cast<std::size_t>(n_atoms));
      }
      continue;
    }
    if (section.empty()) {  // header
      std::istringstream hs(s);
      double a = 0, b = 0;
      std::string k1, k2;
      if (s.find(" atoms") != std::string::npos && s.find("types") == std::string::npos) {
        hs >> n_atoms;
        if (!hs || n_atoms < 0) throw fail(lineno, "cannot read the number of atoms");
        continue;
      }
      if (s.find("atom types") != std::string::npos) {
        hs >> d.atom_types;
        continue;
      }
      if (s.find("xy xz yz") != std::string::npos) throw fail(lineno, "triclinic boxes are not supported");
      hs >> a >> b >> k1 >> k2;
      if (hs) {
        for (int dim = 0; dim < 3; ++dim) {
          const char c = "xyz"[dim];
          if (k1 == std::string(1, c) + "lo" && k2 == std::string(1, c) + "hi") {
            d.lo[dim] = a;
            d.hi[dim] = b;
            have_box[dim] = true;
          }
        }
      }
      continue;  // other header lines (bond types, extra/atom, ...) are ignored
    }
    if (section == "Atoms") {
      if (!parse_numbers(s, num) || (num.size() != 7 && num.size() != 10))
        throw fail(lineno, "Atoms (sphere) line needs 'id type diameter density x y z [ix iy iz]'");
      if (atoms_read >= n_atoms) throw fail(lineno, "more Atoms lines than the header's atom count");
      const long id = static_cast<long>(num[0]);
      const std::size_t i = static_cast<std::size_t>(atoms_read++);
      if (!index_of_id.emplace(id, i).second) throw fail(lineno, "duplicate atom id " + std::to_string(id));
      const int type = static_cast<int>(num[1]);
      if (type < 1) throw fail(lineno, "atom type must be >= 1");
      if (!(num[2] > 0) || !(num[3] > 0)) throw fail(lineno, "diameter and density must be > 0");
      d.grains.tag[i] = id;
      d.grains.material[i] = type - 1;
      d.grains.radius[i] = 0.5 * num[2];
      d.density[i] = num[3];
      d.grains.x[i] = num[4];
      d.grains.y[i] = num[5];
      d.grains.z[i] = num[6];
      if (type > d.atom_types) d.atom_types = type;
    } else if (section == "Velocities") {
      if (!parse_numbers(s, num) || num.size() != 7) throw fail(lineno, "Velocities line needs 'id vx vy vz wx wy wz'");
      auto it = index_of_id.find(static_cast<long>(num[0]));
      if (it == index_of_id.end()) throw fail(lineno, "velocity for unknown atom id");
      const std::size_t i = it->second;
      d.grains.vx[i] = num[1];
      d.grains.vy[i] = num[2];
      d.grains.vz[i] = num[3];
      d.grains.wx[i] = num[4];
      d.grains.wy[i] = num[5];
      d.grains.wz[i] = num[6];
      ++velocities_read;
    }
    // other sections: skipped
  }
  for (int dim = 0; dim < 3; ++dim)
    if (!have_box[dim])
      throw fail(lineno, std::string("missing '") + "xyz"[dim] + "lo " + "xyz"[dim] + "hi' header line");
  if (atoms_read != n_atoms)
    throw fail(lineno,
               "Atoms section has " + std::to_string(atoms_read) + " lines, header says " + std::to_string(n_atoms));
  if (velocities_read != 0 && velocities_read != n_atoms)
    throw fail(lineno, "Velocities section has " + std::to_string(velocities_read) + " lines for " +
                           std::to_string(n_atoms) + " atoms");
  return d;
}

}  // namespace kdem::perf
