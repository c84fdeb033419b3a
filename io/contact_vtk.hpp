#pragma once
// The VTK layer "contacts" (force chains, docs/output.md "VTK files"): this rank's grain-grain
// contacts (io/contact_frame.hpp, each contact once over all ranks) as line cells from grain
// i's centre to grain j's (its periodic image where the pair straddles a periodic boundary,
// so no line spans the box), with cell data normal_force (N, > 0 compression),
// tangential_force (|F_t|, N), overlap (m) and the int64 arrays tag_i < tag_j, bonded, sliding.
#include "io/contact_frame.hpp"
#include "io/vtk_output.hpp"

namespace kdem {

// Always true: a file every frame (empty without contacts), so the collection stays complete.
bool contacts_mesh(const Simulation& sim, ContactFrame& frame, VtkMesh& mesh);

}  // namespace kdem
