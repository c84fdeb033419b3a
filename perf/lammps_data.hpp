#pragma once
// Reader for the LAMMPS data files of the peer benchmarks (../shared/peers/make_data.sh,
// LAMMPS write_data with atom_style sphere): the same grains for kdem as for LAMMPS/LIGGGHTS.
//
// Understood: the "N atoms" and "xlo xhi"/"ylo yhi"/"zlo zhi" header lines (other header lines,
// e.g. "1 atom types", are skipped; a tilted box "xy xz yz" is refused), and the sections
//   Atoms # sphere : id type diameter density x y z [ix iy iz]
//   Velocities     : id vx vy vz wx wy wz     (LAMMPS sphere: omega; optional section)
// Any other section (Masses, Pair Coeffs, ...) is skipped. Tags are the LAMMPS ids; the grain
// order is the file order (write_data writes LAMMPS' own, spatially sorted, order).
// Errors throw kdem::InputError naming PATH:LINE.
#include <array>
#include <string>
#include <vector>

#include "core/domain.hpp"
#include "core/particles.hpp"

namespace kdem::perf {

struct LammpsData {
  std::array<real, 3> lo{0, 0, 0}, hi{0, 0, 0};
  GrainSet grains;            // material = LAMMPS type - 1
  std::vector<real> density;  // per grain (kg/m^3), from the Atoms section
  int atom_types = 0;         // largest type seen
};

LammpsData read_lammps_data(const std::string& path);

}  // namespace kdem::perf
