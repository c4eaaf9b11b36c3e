// The floor: the fastest a durable write can go on this disk. One connection,
// the ledger's pragmas (WAL, synchronous=FULL), and nothing but
// `BEGIN IMMEDIATE; INSERT; COMMIT` in a loop. Every ledger figure is printed
// as a ratio of this one, measured in the same run on the same directory.
#ifndef VALET_BENCH_LEDGER_SQLITE_FLOOR_H_
#define VALET_BENCH_LEDGER_SQLITE_FLOOR_H_

#include <chrono>
#include <string>

#include "bench/support/latency.h"

namespace valet::bench {

struct FloorResult {
  double commits_per_s = 0;
  LatencySummary commit;  // one BEGIN IMMEDIATE; INSERT; COMMIT
};

// Throws std::runtime_error with SQLite's message when the database cannot be used.
FloorResult MeasureSqliteFloor(const std::string& db_path, std::chrono::duration<double> run_for,
                               bool full_sync = true);

}  // namespace valet::bench

#endif  // VALET_BENCH_LEDGER_SQLITE_FLOOR_H_
