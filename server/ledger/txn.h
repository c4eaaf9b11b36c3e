// One ledger operation's unit of work: every mutation is applied to the
// in-memory state at once (so later steps of the same operation, and later
// operations of the same group commit, see it) and recorded in a Change for
// the store. If the commit fails the writer rebuilds the state from the store.
#ifndef VALET_SERVER_LEDGER_TXN_H_
#define VALET_SERVER_LEDGER_TXN_H_

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "server/domain/records.h"
#include "server/ledger/ledger_state.h"
#include "server/store/store.h"

namespace valet {

struct AuditFields {
  AuditKind kind = AuditKind::kEnter;
  std::optional<std::string> car_id;
  std::optional<VertexId> vertex_id;
  std::optional<GrantId> grant_id;
  std::optional<RequestId> request_id;
  std::string detail;
};

class Txn {
 public:
  Txn(LedgerState& state, std::int64_t now_ms) : state_(state), now_ms_(now_ms) {}

  const LedgerState& state() const { return state_; }

  // Appends an audit row chained to the previous one; returns its seq.
  // `path`: the row's AuditRecord::path, for the rows that have one.
  AuditSeq Audit(AuditFields fields, std::vector<VertexId> path = {});

  void InsertHold(HoldRecord hold);
  void UpdateHold(HoldRecord hold);
  void EraseHold(VertexId vertex);
  void PutCar(CarRecord car);
  void PutGrant(GrantRecord grant);      // active grants kept in state; others dropped
  void PutRequest(RequestRecord request); // waiting ones kept in state; others dropped
  void CloseGrants(const std::string& reason) { state_.grants_closed = reason; }
  void Pause(const std::string& car) { state_.paused.insert(car); }
  void Resume(const std::string& car) { state_.paused.erase(car); }
  // The parking manager's rows, committed with this operation; missions
  // put get `since` (the seq of the audit row that records them).
  void SaveManager(ManagerChange change, AuditSeq since);
  GrantId NextGrantId() { return ++state_.last_grant_id; }
  RequestId NextRequestId() { return ++state_.last_request_id; }

  bool empty() const { return change_.empty(); }
  const Change& change() const { return change_; }
  Change TakeChange() { return std::move(change_); }

 private:
  LedgerState& state_;
  std::int64_t now_ms_;
  Change change_;
};

}  // namespace valet

#endif  // VALET_SERVER_LEDGER_TXN_H_
