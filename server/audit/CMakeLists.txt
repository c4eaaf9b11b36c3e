# The audit log's judge: the hash chain, the canonical row content, the
# replay from empty and VerifyAudit. It reads a log through AuditSource
# (which the stores implement) and shares no code with the ledger's rules.
add_library(valet_audit STATIC
  audit_chain.cc
  audit_detail.cc
  audit_replay.cc)
target_include_directories(valet_audit PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(valet_audit PUBLIC valet_domain valet_common PRIVATE OpenSSL::Crypto)
valet_target_defaults(valet_audit)
