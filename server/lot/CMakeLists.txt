add_library(valet_lot STATIC
  corridor.cc
  generator.cc
  graph_file.cc
  lot.cc
  lot_file.cc
  lot_writer.cc
  policy_rules.cc
  summary.cc
  text_file.cc)
target_link_libraries(valet_lot PUBLIC valet_domain valet_common PRIVATE tomlplusplus::tomlplusplus)
valet_target_defaults(valet_lot)
