// Where each benchmark car stands and the path it reserves over and over.
//
// Disjoint: no two cars' paths share a vertex, so the ledger never makes one
// wait for another — what is left is the cost of the transaction itself.
// Shared: every path runs through one hub vertex, so every pair conflicts and
// grants are strictly one at a time (a queue with FIFO promotion). Each car
// has a target of its own: a target is booked by one request at a time.
//
// A car's home is never on another car's path (it would block it for good);
// shared cars stand on leaves (degree-1 role vertices) for that reason.
// The lot may not allow as many cars, or a path of exactly the asked length:
// callers print what they got.
#ifndef VALET_BENCH_LEDGER_BENCH_ROUTES_H_
#define VALET_BENCH_LEDGER_BENCH_ROUTES_H_

#include <string>
#include <vector>

#include "server/lot/lot.h"

namespace valet::bench {

enum class Contention { kDisjoint, kShared };
std::string ContentionName(Contention c);

struct CarRoute {
  VertexId home = 0;
  std::vector<VertexId> path;  // path[0] == home; ends at a role vertex
};

// Up to `cars` routes of about `length` vertices. Deterministic.
std::vector<CarRoute> PickRoutes(const Lot& lot, int cars, int length, Contention contention);

double MeanLength(const std::vector<CarRoute>& routes);

}  // namespace valet::bench

#endif  // VALET_BENCH_LEDGER_BENCH_ROUTES_H_
