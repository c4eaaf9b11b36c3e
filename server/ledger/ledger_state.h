// The ledger's in-memory copy of the committed state, owned by the writer
// thread. It is rebuilt from the store at start and whenever a commit fails,
// so the database stays the single source of truth.
//
// The records are public to read. They change only through the mutators
// (Txn calls them), because each mutator also keeps the indexes in step:
// the rules ask "which grant has this car", "who queues on this vertex" on
// every decision, and answering that by scanning every grant made each
// decision linear in the cars, so a thousand cars cost a core (issue 15).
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

  // Insert or replace the hold on h.vertex_id.
  void PutHold(HoldRecord h);
  void EraseHold(VertexId vertex);
  void PutCar(CarRecord car) { cars[car.car_id] = std::move(car); }
  // Active grants are kept; a grant in any other state is dropped.
  void PutGrant(GrantRecord grant);
  // Waiting requests are kept; a request in any other state is dropped.
  void PutRequest(RequestRecord request);

  const HoldRecord* FindHold(VertexId vertex) const;
  const CarRecord* FindCar(const std::string& car_id) const;
  // The car's active grant of lowest id (a car has at most one); O(log n).
  const GrantRecord* ActiveGrantOf(const std::string& car_id) const;
  // The car's waiting request of lowest id (a car has at most one); O(log n).
  const RequestRecord* WaitingOf(const std::string& car_id) const;
  const std::set<VertexId>& HoldsOf(const std::string& holder) const;
  // The car holds a reserved vertex: it drives a grant (rules.h R2).
  bool HoldsReserved(const std::string& car_id) const;
  // The active grants and the waiting requests whose path ends at `target`,
  // ascending id: who has booked it (rules.h R3).
  const std::set<GrantId>& GrantsTo(VertexId target) const;
  const std::set<RequestId>& RequestsTo(VertexId target) const;

  // rules.h F2: what each active grant still waits to be handed (only
  // grants with claims), and each claimed vertex's queue of claiming
  // grants, ascending id. Derived from the grants and the holds on their
  // paths (follow::ComputeClaims), recomputed for exactly the grants whose
  // path a change touches.
  const std::map<GrantId, std::vector<VertexId>>& claims() const { return claims_; }
  const std::map<VertexId, std::vector<GrantId>>& claim_queues() const { return claim_queues_; }

  // Empty when every index matches a recomputation from the records; else
  // what differs. For the randomized checkers: an index that drifts is a
  // wrong decision later.
  std::string CheckIndexes() const;

 private:
  void RefreshClaims(GrantId grant);
  void RefreshClaimsThrough(VertexId vertex);

  std::unordered_map<std::string, std::set<GrantId>> grants_of_car_;
  std::unordered_map<std::string, std::set<RequestId>> requests_of_car_;
  std::unordered_map<std::string, int> reserved_by_holder_;
  std::unordered_map<VertexId, std::set<GrantId>> grants_through_;  // active grants, by path vertex
  std::unordered_map<VertexId, std::set<GrantId>> grants_to_;       // active grants, by target
  std::unordered_map<VertexId, std::set<RequestId>> requests_to_;   // waiting requests, by target
  std::map<GrantId, std::vector<VertexId>> claims_;
  std::map<VertexId, std::vector<GrantId>> claim_queues_;
};

}  // namespace valet

#endif  // VALET_SERVER_LEDGER_LEDGER_STATE_H_
