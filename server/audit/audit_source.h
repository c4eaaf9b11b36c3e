// Where the audit reads a log from: the rows in seq order and the holds
// table they must explain. The audit defines what it reads; the SQLite and
// PostgreSQL stores implement it, so verifying a log needs no ledger.
#ifndef VALET_SERVER_AUDIT_AUDIT_SOURCE_H_
#define VALET_SERVER_AUDIT_AUDIT_SOURCE_H_

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "common/status.h"
#include "server/domain/records.h"

namespace valet {

// Which rows a ReadAudit returns; every field set narrows it.
struct AuditQuery {
  std::optional<std::string> car_id;
  std::optional<VertexId> vertex_id;
  std::optional<AuditKind> kind;
  std::optional<std::int64_t> since_ms;  // inclusive
  std::optional<std::int64_t> until_ms;  // exclusive
  AuditSeq after_seq = 0;                // rows with seq > after_seq
  std::size_t limit = 0;                 // 0: no limit
};

// Reads the audit log, in seq order. The stores implement it (server/store/)
// on a connection of its own, apart from the Store the ledger writes
// through, so readers (RPC queries, valetctl --db) never wait on the writer.
class AuditSource {
 public:
  virtual ~AuditSource() = default;
  // Calls `sink` for each matching row until it returns false.
  virtual Status ReadAudit(const AuditQuery& query,
                           const std::function<bool(const AuditRecord&)>& sink) = 0;
  // The holds table as committed, for replay checks.
  virtual Result<std::vector<HoldRecord>> ReadHolds() = 0;
  // Runs `reads` (calls of ReadAudit and ReadHolds) so that all of them see
  // one committed state, even while a writer commits meanwhile: the audit log
  // and the holds table of a live database agree only read this way.
  // Default: runs `reads` as is (a source with no concurrent writer).
  virtual Status ReadConsistently(const std::function<Status()>& reads) { return reads(); }
};

}  // namespace valet

#endif  // VALET_SERVER_AUDIT_AUDIT_SOURCE_H_
