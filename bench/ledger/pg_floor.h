// PostgreSQL's own commit floor, for `valet-bench ledger --db postgresql://…`:
// one connection, synchronous_commit on, nothing but `BEGIN; INSERT;
// COMMIT` of an audit-sized row in a loop — the fastest a durable write to
// that server can go. The PostgreSQL cells are printed as ratios of it.
// PgScratch hands each cell a fresh database on the same server.
#ifndef VALET_BENCH_LEDGER_PG_FLOOR_H_
#define VALET_BENCH_LEDGER_PG_FLOOR_H_

#include <chrono>
#include <string>
#include <vector>

#include "bench/ledger/sqlite_floor.h"

namespace valet::bench {

// Throws std::runtime_error with PostgreSQL's message when it cannot be used.
FloorResult MeasurePgFloor(const std::string& uri, std::chrono::duration<double> run_for);

// Fresh databases valet_bench_<pid>_<n> on the server of `uri` (whose user
// needs CREATEDB), dropped again when it ends.
class PgScratch {
 public:
  explicit PgScratch(std::string uri) : uri_(std::move(uri)) {}
  ~PgScratch();
  PgScratch(const PgScratch&) = delete;
  PgScratch& operator=(const PgScratch&) = delete;
  // The URI of a new, empty database.
  std::string Fresh();

 private:
  std::string uri_;
  std::vector<std::string> made_;
};

}  // namespace valet::bench

#endif  // VALET_BENCH_LEDGER_PG_FLOOR_H_
