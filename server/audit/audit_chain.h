// The audit log's hash chain (invariant 6). Each row's hash covers the
// previous row's hash and the row's canonical content, so editing, removing
// or reordering any committed row breaks every hash after it.
#ifndef VALET_SERVER_AUDIT_AUDIT_CHAIN_H_
#define VALET_SERVER_AUDIT_AUDIT_CHAIN_H_

#include <optional>
#include <string>

#include "common/status.h"
#include "server/audit/audit_source.h"
#include "server/domain/records.h"

namespace valet {

// prev_hash of the first row: 64 zeros.
const std::string& GenesisHash();

// Length-prefixed fields, so no two different rows share a content string.
// The path is a trailing field present only when the row has one.
std::string CanonicalContent(const AuditRecord& row);

// Hex SHA-256 of prev_hash followed by CanonicalContent(row).
std::string ChainHash(const std::string& prev_hash, const AuditRecord& row);

struct ChainBreak {
  AuditSeq seq = 0;     // the first row that does not verify
  std::string reason;   // what is wrong with it
};

// Feeds rows in seq order; reports the first bad one.
class ChainVerifier {
 public:
  std::optional<ChainBreak> Feed(const AuditRecord& row);

 private:
  AuditSeq last_seq_ = 0;
  std::string last_hash_ = GenesisHash();
};

// Verifies the whole log of `source`. nullopt: the chain is intact.
Result<std::optional<ChainBreak>> VerifyAuditChain(AuditSource& source);

}  // namespace valet

#endif  // VALET_SERVER_AUDIT_AUDIT_CHAIN_H_
