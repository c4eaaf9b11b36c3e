// The seqs of the rows an audit query returns, in the order it returns them:
// what most audit-query tests compare. A failed read fails the test and
// gives no seqs.
#ifndef VALET_TESTS_SERVER_STORE_AUDIT_SEQS_H_
#define VALET_TESTS_SERVER_STORE_AUDIT_SEQS_H_

#include <gtest/gtest.h>

#include <vector>

#include "common/status.h"
#include "server/audit/audit_source.h"

namespace valet::testing {

inline std::vector<AuditSeq> AuditSeqs(AuditSource& source, const AuditQuery& query) {
  std::vector<AuditSeq> seen;
  Status read = source.ReadAudit(query, [&](const AuditRecord& r) {
    seen.push_back(r.seq);
    return true;
  });
  if (!read.ok()) {
    ADD_FAILURE() << "ReadAudit: " << read.ToString();
    return {};
  }
  return seen;
}

}  // namespace valet::testing

#endif  // VALET_TESTS_SERVER_STORE_AUDIT_SEQS_H_
