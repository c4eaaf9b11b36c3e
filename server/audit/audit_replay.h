// Rebuilds the holds table from the audit log alone, from empty, and checks
// the invariants along the way. It shares no code with the ledger's rules:
// it is the independent witness that the log tells the whole story
// (invariants 1, 3, 4, 6, 9), used by `valetctl audit verify` and the tests.
#ifndef VALET_SERVER_AUDIT_AUDIT_REPLAY_H_
#define VALET_SERVER_AUDIT_AUDIT_REPLAY_H_

#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "common/status.h"
#include "server/audit/audit_source.h"
#include "server/domain/records.h"

namespace valet {

struct ReplayViolation {
  AuditSeq seq = 0;
  std::string what;  // "vertex 7 granted to car-1 while occupied by car-2"
};

class AuditReplay {
 public:
  // Applies one row (rows must come in seq order).
  void Feed(const AuditRecord& row);

  const std::map<VertexId, HoldRecord>& holds() const { return holds_; }
  const std::vector<ReplayViolation>& violations() const { return violations_; }
  AuditSeq rows() const { return rows_; }

  // Differences between the replayed holds and `table`; empty when equal.
  std::vector<std::string> CompareWith(const std::vector<HoldRecord>& table) const;

 private:
  void Violation(const AuditRecord& row, std::string what);
  // An earlier waiter that waits, directly or through other waiters, for
  // `car` may be overtaken by `car` (the figure-9 exemption in the rules).
  // Live waiting requests (rules.h R4), recomputed from the replayed holds.
  std::set<RequestId> LiveRequests() const;
  bool WaitsFor(RequestId id, const std::string& car, const std::set<RequestId>& live) const;
  // The car whose waiting request or grant ends at `target`, if not `car`.
  std::optional<std::string> BookedBy(VertexId target, const std::string& car) const;
  void Take(const AuditRecord& row, VertexId v, const std::string& holder, HoldKind kind,
            std::optional<GrantId> grant);
  void Drop(const AuditRecord& row, VertexId v, const std::optional<std::string>& holder);

  struct Waiting {
    std::string car;
    std::vector<VertexId> path;
  };
  // Pipelined grants (rules.h F1-F5), replayed from grant, handoff and cut
  // rows: each car's latest grant and each vertex's queue of claims.
  struct Granted {
    GrantId id = 0;
    std::vector<VertexId> path;
    bool active = false;
  };
  void FeedGrant(const AuditRecord& row, const std::vector<VertexId>& path);
  void FeedHandoff(const AuditRecord& row);
  void FeedCut(const AuditRecord& row);
  void EndGrant(const std::string& car);
  // Why `h` may not be followed by grant `follower` (F1), or nullopt.
  std::optional<std::string> NotLeaving(const HoldRecord& h, GrantId follower) const;
  // Whether `car` may be paused by an operator (rules.h F6: its holds are
  // not followed, so a waiter behind them is not live). The log cannot say
  // more: a lot-wide pause row does not name its cars, and a restarted
  // server has paused nobody. So this errs towards paused, which only
  // ever excuses an overtaking (R4), never flags one.
  bool Paused(const std::string& car) const {
    return everyone_paused_ || paused_.count(car) > 0;
  }
  std::set<std::string> paused_;
  bool everyone_paused_ = false;
  std::map<std::string, Granted> grants_;
  std::map<VertexId, std::vector<GrantId>> queues_;  // FIFO: the order claims were appended
  std::map<GrantId, std::string> claimant_;          // grant id -> car, for queued grants
  bool pipelining_ = false;  // a grant row said "claims=": the ledger pipelines
  std::map<VertexId, HoldRecord> holds_;
  std::map<RequestId, std::vector<VertexId>> requested_;  // paths of requests not yet resolved
  std::map<RequestId, Waiting> waiting_;
  std::map<std::string, VertexId> grant_target_;  // last vertex of each car's latest grant
  std::vector<ReplayViolation> violations_;
  AuditSeq rows_ = 0;
};

struct AuditVerdict {
  AuditSeq rows = 0;
  std::optional<std::string> chain_break;   // first row whose hash does not verify
  std::vector<ReplayViolation> violations;  // invariant breaches found by replay
  std::vector<std::string> holds_mismatch;  // replay vs holds table
  bool ok() const { return !chain_break && violations.empty() && holds_mismatch.empty(); }
};

// Verifies the hash chain, replays the log and compares with the holds table.
Result<AuditVerdict> VerifyAudit(AuditSource& source);

}  // namespace valet

#endif  // VALET_SERVER_AUDIT_AUDIT_REPLAY_H_
