// Valet's way, decided by the real Ledger (in process, on a scratch SQLite
// database with synchronous=NORMAL so that a simulated hour does not wait on
// thousands of fsyncs): the whole path granted all or nothing, FIFO against
// conflicting requests, each vertex released when the car has left it.
#ifndef VALET_BENCH_FLEET_VALET_STRATEGY_H_
#define VALET_BENCH_FLEET_VALET_STRATEGY_H_

#include <memory>
#include <string>

#include "bench/fleet/strategy.h"

namespace valet::bench {

// Throws std::runtime_error when the ledger cannot be opened.
std::unique_ptr<Strategy> MakeValetStrategy(const Lot& lot, int cars, FleetWorld& world,
                                            const std::string& db_path);

}  // namespace valet::bench

#endif  // VALET_BENCH_FLEET_VALET_STRATEGY_H_
