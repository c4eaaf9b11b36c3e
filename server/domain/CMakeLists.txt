# The domain's vocabulary: ids, hold kinds and states, the records of cars,
# grants, holds, requests, audit rows and missions. Header-light and
# dependency-free, so the lot, the store, the audit, the ledger and the
# manager all build on it without building on each other.
add_library(valet_domain STATIC audit_kind.cc records.cc)
target_include_directories(valet_domain PUBLIC ${PROJECT_SOURCE_DIR})
valet_target_defaults(valet_domain)
