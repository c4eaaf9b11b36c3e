// Who waits for whom among the waiting requests, built once per decision so
// that fairness, liveness and deadlock checks cost O(requests × path length)
// rather than comparing every waiter with every other on every commit.
//
// Liveness (rules.h, "Fairness that cannot freeze"): a waiting request is
// *live* when every vertex of its path[1:] held by someone else is held by a
// car that is moving (it holds a reserved vertex or claims one: its grant is
// in progress), by a car leaving it (rules.h F1, with pipelining), or by a
// car whose own waiting request is live — the least fixed point, so
// a ring of standing cars waiting for each other is not live. Blocks,
// quarantines and cars standing with no request make a request dead.
//
// Edges (used by Reaches, the figure-9 exemption): a waiting car → every car
// holding a vertex of its path, and → every car with an earlier *live*
// waiting request that needs a vertex of its path. Only the nearest earlier
// one per vertex is stored: the live requests for a vertex form a chain in
// which each has an edge to the one before, so the rest are reached through
// it and Reaches answers the same. Stored whole, the edges of n requests
// queued on one vertex were n^2/2, and every search walked them.
//
// Building costs O(requests × path length) plus the holds of the cars
// the requests wait on; nothing scans every hold or grant of the lot.
#ifndef VALET_SERVER_LEDGER_WAIT_GRAPH_H_
#define VALET_SERVER_LEDGER_WAIT_GRAPH_H_

#include <map>
#include <set>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "server/ledger/ledger_state.h"

namespace valet {

class WaitGraph {
 public:
  // REQUIRES: `state` is not changed while this graph is used.
  explicit WaitGraph(const LedgerState& state);

  // Live waiting requests with id < `before`, of cars other than `car`, that
  // need a vertex of path[1:]; ascending id.
  std::vector<RequestId> EarlierSharing(const std::vector<VertexId>& path, RequestId before,
                                        const std::string& car) const;

  // True when `waiter` waits, directly or through other waiting cars, for `car`.
  bool Reaches(const std::string& waiter, const std::string& car) const;

  // The request can still be granted by cars that are moving or about to move.
  bool Live(RequestId request) const { return live_.count(request) > 0; }
  // The car holds a reserved vertex: it drives a grant and will free what it passes.
  // Or it claims a vertex: a follower drives as soon as it is handed over (F5).
  bool Moving(const std::string& car) const {
    return state_.HoldsReserved(car) || claimants_.count(car) > 0;
  }

 private:
  void FindLive();

  const LedgerState& state_;
  std::unordered_map<VertexId, std::vector<RequestId>> wanted_;  // ascending ids
  std::unordered_set<std::string> claimants_;
  std::unordered_set<RequestId> live_;
  std::map<std::string, std::set<std::string>> edges_;
  mutable std::map<std::string, std::set<std::string>> reach_;  // memo of Reaches
};

}  // namespace valet

#endif  // VALET_SERVER_LEDGER_WAIT_GRAPH_H_
