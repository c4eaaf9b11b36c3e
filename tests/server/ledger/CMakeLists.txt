valet_add_test(NAME ledger_test LABEL unit
  SOURCES ledger_test.cc
  LIBS valet_ledger)
target_include_directories(ledger_test PRIVATE ${PROJECT_SOURCE_DIR})

valet_add_test(NAME ledger_stress_test LABEL unit TIMEOUT 600
  SOURCES ledger_stress_test.cc
  LIBS valet_ledger valet_planner)
target_include_directories(ledger_stress_test PRIVATE ${PROJECT_SOURCE_DIR})
