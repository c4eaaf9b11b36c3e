// Where `valet-bench swarm` cars drive: each car back and forth between two
// adjacent vertices of its own, so no car ever waits for another and every
// grant measures the server, not the traffic.
#ifndef VALET_BENCH_SWARM_PAIR_LOT_H_
#define VALET_BENCH_SWARM_PAIR_LOT_H_

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "server/lot/lot.h"

namespace valet::bench {

using VertexPair = std::pair<VertexId, VertexId>;

// A lot of `cars` pairs of adjacent parking vertices (pair i is 2i+1 and
// 2i+2) on a grid in the 100 × 100 arena, written as NAME.toml and
// NAME.graph into `dir`. Returns the lot file's path.
// Throws std::runtime_error when the lot cannot be built or written.
std::string WritePairLot(const std::string& dir, int cars);

// Disjoint pairs of adjacent vertices that both have a role, in id order
// (greedy): the missions a lot offers cars that must never meet.
std::vector<VertexPair> DisjointRolePairs(const Lot& lot);

}  // namespace valet::bench

#endif  // VALET_BENCH_SWARM_PAIR_LOT_H_
