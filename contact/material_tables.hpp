#pragma once
// Stages whose per-pair law parameters are mixed on the host from the materials
// (contact/material_table.hpp): the grain-grain pair stage and the wall stage. A [[phase]]
// that changes friction or rolling resistance refills their tables once, at its start: host
// mixing and one deep_copy per table into the same device allocation; nothing per step.
#include "contact/contact_settings.hpp"

namespace kdem {

// The settings the tables are mixed from.
struct PairTableSettings {
  ContactSettings contact;
  MaterialList materials;
};

class MaterialTables {
 public:
  virtual ~MaterialTables() = default;
  // Refill every table from `s` (the same law and the same number of materials as at
  // construction; InputError otherwise).
  virtual void refill_tables(const PairTableSettings& s) = 0;
};

}  // namespace kdem
