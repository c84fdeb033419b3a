#include "io/contact_vtk.hpp"

#include <cmath>

namespace kdem {

bool contacts_mesh(const Simulation& sim, ContactFrame& frame, VtkMesh& mesh) {
  const ContactRecords& c = frame.contacts(sim);
  VtkMesh::Array normal_force{"normal_force", 1, {}}, tangential{"tangential_force", 1, {}}, overlap{"overlap", 1, {}};
  std::vector<std::int64_t> tag_i, tag_j, bonded, sliding;
  for (std::size_t k = 0; k < c.size(); ++k) {
    const double* xi = &c.centre_i[3 * k];
    const double* b = &c.branch[3 * k];  // x_i - x_j
    const double* ft = &c.tangential[3 * k];
    const std::int64_t first = static_cast<std::int64_t>(mesh.point_count());
    mesh.points.insert(mesh.points.end(), {xi[0], xi[1], xi[2], xi[0] - b[0], xi[1] - b[1], xi[2] - b[2]});
    mesh.lines.push_back({first, first + 1});
    normal_force.values.push_back(c.normal_force[k]);
    tangential.values.push_back(std::sqrt(ft[0] * ft[0] + ft[1] * ft[1] + ft[2] * ft[2]));
    overlap.values.push_back(c.overlap[k]);
    tag_i.push_back(c.tag_i[k]);
    tag_j.push_back(c.tag_j[k]);
    bonded.push_back(c.bonded[k]);
    sliding.push_back(c.sliding[k]);
  }
  mesh.cell_data = {normal_force, tangential, overlap};
  mesh.cell_ids = {{"tag_i", std::move(tag_i)},
                   {"tag_j", std::move(tag_j)},
                   {"bonded", std::move(bonded)},
                   {"sliding", std::move(sliding)}};
  return true;
}

}  // namespace kdem
