// What one grant+release benchmark cell measured, whichever way it reached
// the ledger (in process or through valet-server).
#ifndef VALET_BENCH_LEDGER_CYCLE_RESULT_H_
#define VALET_BENCH_LEDGER_CYCLE_RESULT_H_

#include <chrono>
#include <cstdint>
#include <string>

#include "bench/support/latency.h"

namespace valet::bench {

// How a car gives its grant back before asking again.
enum class GiveBack {
  kStopAt,       // one StopAt(path[0]): the grant ends where the car stands
  kReleaseEach,  // ReleaseVertex on every reserved vertex, target first
};
std::string GiveBackName(GiveBack g);

struct CycleResult {
  int cars = 0;
  double path_length = 0;     // mean vertices per path actually used
  std::uint64_t cycles = 0;   // grant + give back
  std::uint64_t ops = 0;      // ledger calls (Reserve, StopAt, Release): each a transaction alone
  std::uint64_t errors = 0;   // calls that failed; printed, and should be 0
  std::uint64_t commits = 0;  // transactions the writer committed (in process only)
  double seconds = 0;
  LatencySummary grant;       // Reserve call until the car holds its path (queueing included)
  LatencySummary op;          // every ledger call
  std::string first_error;

  double ops_per_s() const { return seconds > 0 ? static_cast<double>(ops) / seconds : 0; }
  double cycles_per_s() const { return seconds > 0 ? static_cast<double>(cycles) / seconds : 0; }
};

}  // namespace valet::bench

#endif  // VALET_BENCH_LEDGER_CYCLE_RESULT_H_
