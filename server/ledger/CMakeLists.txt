add_library(valet_ledger STATIC
  follow.cc
  grant_board.cc
  wait_graph.cc
  ledger.cc
  ledger_state.cc
  rules.cc
  txn.cc)
target_include_directories(valet_ledger PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(valet_ledger PUBLIC valet_audit valet_store valet_metrics valet_lot valet_domain valet_common Threads::Threads)
valet_target_defaults(valet_ledger)
