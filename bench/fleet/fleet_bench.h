// `valet-bench fleet`: every strategy on the same mission script, per lot and
// fleet size, in one run; a table on stdout and an SVG plot.
#ifndef VALET_BENCH_FLEET_FLEET_BENCH_H_
#define VALET_BENCH_FLEET_FLEET_BENCH_H_

#include <ostream>
#include <string>
#include <vector>

#include "bench/fleet/mission_script.h"

namespace valet::bench {

struct FleetBenchOptions {
  std::vector<std::string> lots = {"seed-16", "gen-200", "gen-1000"};
  // 200 runs with --cars 5,20,50,200: the lock strategies take
  // milliseconds, but the Valet ledger's promotion and deadlock checks grow
  // super-linearly with the waiting queue (see bench/README.md).
  std::vector<int> cars = {5, 20, 50};
  std::vector<std::string> strategies = {"valet",     "valet-pipelined", "variant-4",
                                         "csharp",    "semaphore",       "next-vertex"};
  ScriptParams script;
  std::string svg;  // where the plot goes
  std::string dir;  // scratch databases for the Valet ledger
};

// Returns 0, or 1 when a run stalled or failed.
int RunFleetBench(const FleetBenchOptions& options, std::ostream& out);

}  // namespace valet::bench

#endif  // VALET_BENCH_FLEET_FLEET_BENCH_H_
