// Grant+release cycles through a real valet-server: one GrpcCar per route,
// each on its own thread and connection, ReservePath (waiting) then
// ReleaseVertex on every reserved vertex, target first.
#ifndef VALET_BENCH_LEDGER_GRPC_CYCLES_H_
#define VALET_BENCH_LEDGER_GRPC_CYCLES_H_

#include <chrono>
#include <string>
#include <vector>

#include "bench/ledger/bench_routes.h"
#include "bench/ledger/cycle_result.h"

namespace valet::bench {

struct GrpcCell {
  std::string server_binary;
  std::string lot_file;
  std::vector<CarRoute> routes;
  std::chrono::duration<double> run_for{2.0};
  std::string db_path;
  std::string log_path;
};

// Throws std::runtime_error when the server does not start or a car cannot enter.
CycleResult RunGrpcCycles(const GrpcCell& cell);

}  // namespace valet::bench

#endif  // VALET_BENCH_LEDGER_GRPC_CYCLES_H_
