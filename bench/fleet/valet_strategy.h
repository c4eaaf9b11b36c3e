// Valet's way, decided by the real Ledger (in process, on a scratch SQLite
// database with synchronous=NORMAL so that a simulated hour does not wait on
// thousands of fsyncs): the whole path granted all or nothing, FIFO against
// conflicting requests, each vertex released when the car has left it.
// `pipelined` ("valet-pipelined"): the lot's policy.pipelining on, so a path
// is granted behind cars driving away from its vertices and a car enters a
// claimed vertex only once it is handed over (server/ledger/rules.h F1-F5).
#ifndef VALET_BENCH_FLEET_VALET_STRATEGY_H_
#define VALET_BENCH_FLEET_VALET_STRATEGY_H_

#include <memory>
#include <string>

#include "bench/fleet/strategy.h"

namespace valet::bench {

// Throws std::runtime_error when the ledger cannot be opened.
std::unique_ptr<Strategy> MakeValetStrategy(const Lot& lot, int cars, FleetWorld& world,
                                            const std::string& db_path, bool pipelined = false);

}  // namespace valet::bench

#endif  // VALET_BENCH_FLEET_VALET_STRATEGY_H_
