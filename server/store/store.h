// The narrow interface between the ledger and its database. The ledger owns
// every decision and hands the store finished records; the store's only jobs
// are to make a batch of changes durable all-or-nothing, to load the latest
// committed image at start, and to read the audit log back.
#ifndef VALET_SERVER_STORE_STORE_H_
#define VALET_SERVER_STORE_STORE_H_

#include <cstddef>
#include <functional>
#include <optional>
#include <span>
#include <string>

#include "common/status.h"
#include "server/store/records.h"

namespace valet {

class Store {
 public:
  virtual ~Store() = default;

  // The last committed state.
  virtual Result<LedgerImage> Load() = 0;

  // Applies all `changes` in one transaction. OK means durable (per the
  // configured synchronous level); any error means none of it was applied.
  // UNAVAILABLE when another process holds the write lock past the busy timeout.
  virtual Status Commit(std::span<const Change> changes) = 0;
};

struct AuditQuery {
  std::optional<std::string> car_id;
  std::optional<VertexId> vertex_id;
  std::optional<std::string> kind;
  std::optional<std::int64_t> since_ms;  // inclusive
  std::optional<std::int64_t> until_ms;  // exclusive
  AuditSeq after_seq = 0;                // rows with seq > after_seq
  std::size_t limit = 0;                 // 0: no limit
};

// Reads the audit log, in seq order. Separate from Store so readers (RPC
// queries, valetctl --db) use their own connection and never wait on the writer.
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

#endif  // VALET_SERVER_STORE_STORE_H_
