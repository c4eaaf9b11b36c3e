valet_add_test(NAME ledger_test LABEL unit
  SOURCES ledger_test.cc
  LIBS valet_ledger)
target_include_directories(ledger_test PRIVATE ${PROJECT_SOURCE_DIR})
