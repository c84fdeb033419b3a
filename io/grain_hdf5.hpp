#pragma once
// HDF5 grain files: [grains] file = "*.h5" / "*.hdf5" (SCENES.md: "file (CSV/HDF5)").
//
// Two layouts, told apart by the root attribute format:
//  - a kdem time series (format = "kdem-series", io/series.hpp): the grains of its LAST frame,
//    so a run can start from where another run's series ended (the frame needs the `position`
//    and `radius` fields; `velocity`, `angular_velocity`, `material`, `tag` are used if written);
//  - any other HDF5 file: datasets at the root, one row per grain, named as the CSV columns
//    or as the series fields: `position` (N, 3) or `x`, `y`, `z` (N); `radius` (N); optional
//    `velocity` (N, 3) or `vx`, `vy`, `vz`; `angular_velocity` (N, 3) or `wx`, `wy`, `wz`;
//    `material` (integer, a 0-based index into the scene's materials); `tag` (integer). Any
//    floating-point or integer width is read. Another dataset at the root is refused (as an
//    unknown CSV column is).
// Values are only read here; validate_grains() checks them (finite, radius > 0, in the box,
// tags unique, overlaps) and names the row through `where`.
#include <string>

#include "contact/material.hpp"
#include "core/particles.hpp"

namespace kdem {

struct GrainFileHdf5 {
  GrainSet grains;
  std::string source;  // "series frame 12000 of PATH" or "PATH"
};

// Errors (InputError): "PATH: ..." naming the dataset, its shape or the missing field.
GrainFileHdf5 read_grain_hdf5(const std::string& path, const MaterialList& materials, int default_material);

}  // namespace kdem
