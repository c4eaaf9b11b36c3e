// Who waits for whom among the waiting requests, built once per decision so
// that fairness and deadlock checks cost O(requests × path length) rather
// than comparing every waiter with every other on every commit.
//
// Edges (before any exemption): a waiting car → every car holding a vertex
// of its path, and → every car with an earlier waiting request that needs a
// vertex of its path.
#ifndef VALET_SERVER_LEDGER_WAIT_GRAPH_H_
#define VALET_SERVER_LEDGER_WAIT_GRAPH_H_

#include <map>
#include <set>
#include <string>
#include <unordered_map>
#include <vector>

#include "server/ledger/ledger_state.h"

namespace valet {

class WaitGraph {
 public:
  // REQUIRES: `state` is not changed while this graph is used.
  explicit WaitGraph(const LedgerState& state);

  // Waiting requests with id < `before`, of cars other than `car`, that need
  // a vertex of path[1:]; ascending id.
  std::vector<RequestId> EarlierSharing(const std::vector<VertexId>& path, RequestId before,
                                        const std::string& car) const;

  // True when `waiter` waits, directly or through other waiting cars, for `car`.
  bool Reaches(const std::string& waiter, const std::string& car) const;

 private:
  const LedgerState& state_;
  std::unordered_map<VertexId, std::vector<RequestId>> wanted_;  // ascending ids
  std::map<std::string, std::set<std::string>> edges_;
  mutable std::map<std::string, std::set<std::string>> reach_;  // memo of Reaches
};

}  // namespace valet

#endif  // VALET_SERVER_LEDGER_WAIT_GRAPH_H_
