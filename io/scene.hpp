#pragma once
// A scene: everything a run needs, as plain data. Filled by the TOML reader (io/scene_reader)
// or by code, consumed by build_simulation (io/build_simulation).
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "boundary/group_drive.hpp"
#include "boundary/membrane_settings.hpp"
#include "boundary/periodic_cell_settings.hpp"
#include "boundary/phase.hpp"
#include "boundary/user_columns.hpp"
#include "boundary/wall.hpp"
#include "contact/bond_settings.hpp"
#include "contact/contact_settings.hpp"
#include "core/domain.hpp"
#include "core/particles.hpp"
#include "core/scene_variables.hpp"
#include "core/simulation.hpp"

namespace kdem {

// A [[group]]: its grains and its motion (boundary/group_drive.hpp: fixed, a constant velocity,
// a driven velocity or displacement, a spin; none of them: a group that only names grains).
struct GroupSpec : GroupMotionSpec {
  std::string name;
  std::vector<tag_t> ids;
};

struct OutputSettings {
  std::string dir = "out";
  // 0 = never. Checkpoints, series and VTK files are written after the step they name
  // (docs/output.md); checkpoint_keep = how many of the newest checkpoints are kept.
  long checkpoint_every = 0;
  int checkpoint_keep = 3;
  long series_every = 0;
  std::vector<std::string> series_fields;  // empty: io/series.hpp's default set
  long vtk_every = 0;
  // The progress line on stderr (io/progress.hpp): the thermo columns it shows (given = the
  // scene set the key, possibly to []; else the default set), where each was given
  // ("file:line:col" for messages), and the seconds between lines when stderr is not a terminal.
  std::vector<std::string> progress_columns;
  bool progress_columns_given = false;
  std::vector<std::string> progress_columns_where;
  double progress_interval = 10.0;
  // Receivers (boundary/receivers.hpp): [[group]] names whose signals go to DIR/signals.csv
  // every receivers_every steps; where each was given ("file:line:col: output.receivers[k]").
  std::vector<std::string> receivers;
  std::vector<std::string> receivers_where;
  long receivers_every = 1;
  // [[output.column]]: user columns of thermo.csv, after the built-in ones (boundary/user_columns.hpp).
  std::vector<UserColumnSpec> columns;
};

struct Scene {
  std::string source_path;  // the scene file ("" when built in code)
  std::string source_text;  // its text, for checkpoints
  RunSettings run;
  // [variables] (boundary/scene_variables.hpp), resolved to numbers by the reader, --set
  // overrides applied; in the [variables] table's order (toml++: sorted by name).
  SceneVariables variables;
  std::uint64_t seed = 42;  // [run] seed: the grain generator's random seed
  bool dt_auto = false;     // dt = "auto": safety x critical time step
  real dt_safety = 0.2;
  bool force_dt = false;  // accept a dt above the critical step
  DomainSettings domain;
  MaterialList materials;
  ContactSettings contact;
  std::optional<DampingSettings> damping;             // absent = no damping stage
  std::optional<MembraneSettings> membrane;           // [membrane]; absent = no membrane stage
  std::optional<PeriodicCellSettings> periodic_cell;  // [periodic_cell]; absent = a fixed box
  std::optional<BondSettings> bond;                   // [bond]; absent = no bond state at all
  GrainSet grains;                                    // tags 0..n-1 unless the source gave them
  std::string grains_source;                          // how the grains were made, for `kdem check` and logs
  std::vector<GroupSpec> groups;
  std::vector<WallSpec> walls;    // [[wall]] (io/scene_walls.cpp)
  std::vector<PhaseSpec> phases;  // [[phase]] (io/scene_walls.cpp); empty = one run of run.steps
  // [sample] axial_axis = "x" | "y" | "z": the axis of axial_strain (-1: not given; the rule of
  // boundary/sample_strain.hpp then picks it).
  int sample_axial_axis = -1;
  OutputSettings output;
  // Where keys were given (dotted key -> "file:line:col" or "--set key=value"), for errors
  // found after reading (build_simulation's dt check). Filled by the reader; may be empty.
  std::map<std::string, std::string> locations;
};

}  // namespace kdem
