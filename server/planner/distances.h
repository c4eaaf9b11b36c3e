// Path lengths from every vertex to one target: the question "which car gets
// there soonest" asked of the whole lot at once, so the parking manager
// compares hundreds of cars with one search per pick-up vertex instead of one
// per car.
#ifndef VALET_SERVER_PLANNER_DISTANCES_H_
#define VALET_SERVER_PLANNER_DISTANCES_H_

#include <limits>
#include <unordered_set>
#include <vector>

#include "server/lot/lot.h"

namespace valet {

inline constexpr double kNoRoute = std::numeric_limits<double>::infinity();

// By lot index (Lot::IndexOf): the length of the shortest path from that
// vertex to `to`, following edges in their direction, or kNoRoute. A path
// may start on a vertex of `impassable` (a car stands where it stands) but
// never pass through one, nor end on one unless it is `to` itself.
// Dijkstra on the reversed edges: O((V + E) log V) time, O(V + E) memory.
// REQUIRES: `to` is in the lot.
std::vector<double> DistancesTo(const Lot& lot, VertexId to,
                                const std::unordered_set<VertexId>& impassable = {});

}  // namespace valet

#endif  // VALET_SERVER_PLANNER_DISTANCES_H_
