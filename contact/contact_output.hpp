#pragma once
// What the output frames take from the pair records (contact/contact_records.hpp), computed at
// those frames only:
//  - owned_contacts: this rank's contacts, each contact once over all ranks (a pair with a
//    ghost partner is listed by both owners, and twice on one rank across a periodic boundary:
//    the row with the smaller tag keeps it, as the bond output does), in the canonical
//    orientation (i = the smaller tag), sorted by (i, j);
//  - grain_stress: the Love-Weber stress of each owned grain (Pa, compression positive, as the
//    sample's stress, boundary/sample_stress.hpp):
//        sigma_i = -(1 / V_i) sum over the grain's records c of f_c (x) l_c,
//    f_c the record's force on grain i, l_c = point_c - x_i, V_i = (4/3) pi R_i^3; row-major
//    (9 per grain, sigma[3 a + b] = -(1/V) sum f_a l_b). Over every grain,
//    sum V_i sigma_i = the contact-law and bond moment M of the sample stress (the contacts of
//    walls and the membrane are not records and are not included). One work item per owned
//    grain sums its records (its row in partner-tag order, then its column in row-tag order):
//    no atomics, the same bits whenever the list was rebuilt.
#include <cstdint>
#include <vector>

#include "contact/contact_records.hpp"

namespace kdem {

// This rank's contacts (index c; vectors 3 per contact).
struct ContactRecords {
  std::vector<std::int64_t> tag_i, tag_j;                                  // tag_i < tag_j
  std::vector<double> point, normal, force, tangential, branch, centre_i;  // 3 per contact
  std::vector<double> normal_force, overlap;
  std::vector<std::uint8_t> sliding, bonded;
  std::size_t size() const { return tag_i.size(); }
};

// The records of `rec` (the current list's) this rank writes, sorted by (tag_i, tag_j).
ContactRecords owned_contacts(const Simulation& sim, const PairRecordView& rec);

// 9 values per owned grain (row-major tensor), in the local order of the owned grains.
std::vector<double> grain_stress(const Simulation& sim, const PairRecordView& rec);

}  // namespace kdem
