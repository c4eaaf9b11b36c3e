# The audit's verdict on logs the ledger wrote (the ledger only produces the
# input: valet_audit itself does not depend on it).
valet_add_test(NAME audit_verify_test LABEL unit
  SOURCES audit_verify_test.cc
  LIBS valet_audit valet_ledger)
target_include_directories(audit_verify_test PRIVATE ${PROJECT_SOURCE_DIR})

# The chain alone, over rows in memory: valet_audit needs neither store nor ledger.
valet_add_test(NAME audit_chain_test LABEL unit
  SOURCES audit_chain_test.cc
  LIBS valet_audit)
target_include_directories(audit_chain_test PRIVATE ${PROJECT_SOURCE_DIR})

# The replay alone, over hand-written logs.
valet_add_test(NAME audit_replay_test LABEL unit
  SOURCES audit_replay_test.cc
  LIBS valet_audit)
target_include_directories(audit_replay_test PRIVATE ${PROJECT_SOURCE_DIR})
