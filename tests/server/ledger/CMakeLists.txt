valet_add_test(NAME ledger_test LABEL unit
  SOURCES ledger_test.cc
  LIBS valet_ledger)
target_include_directories(ledger_test PRIVATE ${PROJECT_SOURCE_DIR})

valet_add_test(NAME ledger_grant_board_test LABEL unit
  SOURCES grant_board_test.cc
  LIBS valet_ledger)
target_include_directories(ledger_grant_board_test PRIVATE ${PROJECT_SOURCE_DIR})

valet_add_test(NAME ledger_view_test LABEL unit TSAN
  SOURCES view_test.cc
  LIBS valet_ledger valet_planner)
target_include_directories(ledger_view_test PRIVATE ${PROJECT_SOURCE_DIR})

valet_add_test(NAME ledger_stress_test LABEL unit TIMEOUT 600 TSAN
  SOURCES ledger_stress_test.cc
  LIBS valet_ledger valet_planner valet_pg_cluster)
target_include_directories(ledger_stress_test PRIVATE ${PROJECT_SOURCE_DIR})

add_executable(ledger_crash_child ledger_crash_child.cc)
valet_target_defaults(ledger_crash_child)
target_include_directories(ledger_crash_child PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(ledger_crash_child PRIVATE valet_ledger valet_planner GTest::gtest)

valet_add_test(NAME ledger_crash_test LABEL unit TIMEOUT 600
  SOURCES ledger_crash_test.cc
  LIBS valet_ledger)
target_include_directories(ledger_crash_test PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(ledger_crash_test PRIVATE
  LEDGER_CRASH_CHILD="$<TARGET_FILE:ledger_crash_child>")
add_dependencies(ledger_crash_test ledger_crash_child)

valet_add_test(NAME ledger_fault_test LABEL unit TIMEOUT 600
  SOURCES ledger_fault_test.cc ../store/fault_vfs.cc
  LIBS valet_ledger SQLite::SQLite3)
target_include_directories(ledger_fault_test PRIVATE ${PROJECT_SOURCE_DIR})

valet_add_test(NAME ledger_liveness_rules_test LABEL unit
  SOURCES liveness_rules_test.cc
  LIBS valet_ledger)
target_include_directories(ledger_liveness_rules_test PRIVATE ${PROJECT_SOURCE_DIR})

valet_add_test(NAME ledger_resync_rules_test LABEL unit
  SOURCES resync_rules_test.cc
  LIBS valet_ledger)
target_include_directories(ledger_resync_rules_test PRIVATE ${PROJECT_SOURCE_DIR})

valet_add_test(NAME ledger_pipelined_test LABEL unit
  SOURCES pipelined_test.cc
  LIBS valet_ledger)
target_include_directories(ledger_pipelined_test PRIVATE ${PROJECT_SOURCE_DIR})

# A transaction's Change comes out to its in-memory holds, whatever it did to a vertex.
valet_add_test(NAME ledger_txn_test LABEL unit
  SOURCES txn_test.cc
  LIBS valet_ledger)
target_include_directories(ledger_txn_test PRIVATE ${PROJECT_SOURCE_DIR})
