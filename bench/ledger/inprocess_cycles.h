// Grant+release cycles against the in-process Ledger (no gRPC): one thread
// per car, each reserving its route and giving it back as fast as it can, on
// a fresh database with synchronous=FULL.
#ifndef VALET_BENCH_LEDGER_INPROCESS_CYCLES_H_
#define VALET_BENCH_LEDGER_INPROCESS_CYCLES_H_

#include <chrono>
#include <string>
#include <vector>

#include "bench/ledger/bench_routes.h"
#include "bench/ledger/cycle_result.h"
#include "server/lot/lot.h"

namespace valet::bench {

struct InProcessCell {
  std::vector<CarRoute> routes;
  std::size_t max_group = 64;  // LedgerOptions::max_group; 1 disables group commit
  GiveBack give_back = GiveBack::kStopAt;
  std::chrono::duration<double> run_for{2.0};
  std::string db_path;
};

// Throws std::runtime_error when the ledger cannot be opened or a car cannot enter.
CycleResult RunInProcessCycles(const Lot& lot, const InProcessCell& cell);

}  // namespace valet::bench

#endif  // VALET_BENCH_LEDGER_INPROCESS_CYCLES_H_
