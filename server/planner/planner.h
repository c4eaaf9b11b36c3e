// Shortest paths through the lot, by Euclidean edge length (A* with the
// straight-line distance, which never overestimates, so paths are optimal).
// Pure function of the lot and the options: the ledger decides what to grant.
#ifndef VALET_SERVER_PLANNER_PLANNER_H_
#define VALET_SERVER_PLANNER_PLANNER_H_

#include <unordered_set>
#include <vector>

#include "common/status.h"
#include "server/lot/lot.h"

namespace valet {

struct PlanOptions {
  std::unordered_set<VertexId> avoid;  // vertices occupied by other cars etc.; never avoid `from`
};

// Shortest path from → to inclusive, following edges in their direction.
// NOT_FOUND: unknown from/to (the message names the id).
// INVALID_ARGUMENT: `to` has no role ("vertex 7 is an intersection; targets
//   must be dropoff/pickup/charging/parking").
// FAILED_PRECONDITION: no path; the message says whether avoidance caused it.
// from == to → {from}.
// O((V + E) log V) time, O(V) memory per call.
Result<std::vector<VertexId>> PlanPath(const Lot& lot, VertexId from, VertexId to,
                                       const PlanOptions& options = {});

// Sum of Euclidean edge lengths; 0 for fewer than two vertices.
// REQUIRES: every id is in the lot.
double PathLength(const Lot& lot, const std::vector<VertexId>& path);

}  // namespace valet

#endif  // VALET_SERVER_PLANNER_PLANNER_H_
