// The ledger's in-memory copy of the committed state, owned by the writer
// thread. It is rebuilt from the store at start and whenever a commit fails,
// so the database stays the single source of truth.
#ifndef VALET_SERVER_LEDGER_LEDGER_STATE_H_
#define VALET_SERVER_LEDGER_LEDGER_STATE_H_

#include <map>
#include <optional>
#include <set>
#include <string>
#include <unordered_map>
#include <vector>

#include "server/domain/records.h"
#include "server/store/store.h"

namespace valet {

struct LedgerState {
  std::unordered_map<VertexId, HoldRecord> holds;
  std::map<std::string, std::set<VertexId>> holds_by_holder;
  std::map<std::string, CarRecord> cars;
  std::map<GrantId, GrantRecord> active_grants;
  std::map<RequestId, RequestRecord> waiting;  // FIFO: ascending request id
  AuditSeq last_seq = 0;
  std::string last_hash;
  GrantId last_grant_id = 0;
  RequestId last_request_id = 0;
  // Set by CloseGrants (an ordered shutdown). Memory only, on purpose: a
  // restarted server is a new day of operation. Survives reloads.
  std::optional<std::string> grants_closed;
  // The lot's policy.pipelining (rules.h F1-F5). Memory only: it comes from
  // the lot file, set by the writer at start and kept across reloads.
  bool pipelining = false;
  // Cars an operator paused (rules.h F6): never followed until resumed.
  // Memory only, like the sessions' paused flag: a restarted server has
  // paused nobody, and a car granted behind one then simply waits.
  std::set<std::string> paused;

  static LedgerState FromImage(const LedgerImage& image);

  const HoldRecord* FindHold(VertexId vertex) const;
  const CarRecord* FindCar(const std::string& car_id) const;
  const GrantRecord* ActiveGrantOf(const std::string& car_id) const;
  const RequestRecord* WaitingOf(const std::string& car_id) const;
  const std::set<VertexId>& HoldsOf(const std::string& holder) const;
};

}  // namespace valet

#endif  // VALET_SERVER_LEDGER_LEDGER_STATE_H_
