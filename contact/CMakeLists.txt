# Contact laws (header-only templates), the materials table, damping stages and the factory
# that maps a scene's law to the closed list of compiled pair kernels.
add_library(kdem_contact
  material_table.cpp
  damping_stage.cpp
  energy_audit_stage.cpp
  energy_audit_pairs.cpp
  contact_factory.cpp
  bond_settings.cpp
  bond_book.cpp
  contact_output.cpp
)
add_library(kdem::contact ALIAS kdem_contact)
target_include_directories(kdem_contact PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:include/kdem>)
target_compile_features(kdem_contact PUBLIC cxx_std_17)
target_link_libraries(kdem_contact PUBLIC kdem::core)
