// The energy-audited pair kernels (PairStage<Law, Bonded, true> for every law), compiled apart
// from the plain ones (contact_factory.cpp); make_pair_stage picks them for [run] energy_audit.
#include "contact/pair_stage_factory.hpp"

namespace kdem {

template std::unique_ptr<Stage> make_pair_stage_of<true>(const ContactSettings&, const MaterialList&,
                                                         const BondSettings*);

}  // namespace kdem
