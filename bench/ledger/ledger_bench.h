// `valet-bench ledger`: the SQLite floor, the in-process ledger, group commit
// on and off, and the ledger through valet-server — every throughput printed
// as a ratio of the floor measured in the same run.
#ifndef VALET_BENCH_LEDGER_LEDGER_BENCH_H_
#define VALET_BENCH_LEDGER_LEDGER_BENCH_H_

#include <ostream>
#include <string>
#include <vector>

namespace valet::bench {

struct LedgerBenchOptions {
  double seconds = 2.0;                 // per cell
  std::string dir;                      // where the databases go (same disk as the floor)
  std::vector<std::string> lots = {"seed-16", "gen-1000", "gen-10000"};
  std::vector<int> cars = {1, 4, 16, 64};
  std::vector<int> lengths;             // empty: {2,4} on lots under 50 vertices, else {2,10,50}
  std::vector<std::string> sections = {"floor", "inprocess", "group", "grpc"};
  std::string group_lot = "gen-1000";   // where group commit is compared
  int group_length = 10;
  std::vector<int> grpc_clients = {1, 4, 16};
  std::string grpc_lot = "gen-1000";
  int grpc_length = 10;
  std::string server_binary;            // valet-server
  // --db postgresql://…: every cell on a fresh database of that server
  // (its user needs CREATEDB), beside PostgreSQL's own commit floor; the
  // SQLite floor is still measured in `dir`, for comparison. Empty: SQLite.
  std::string pg_uri;
};

// Prints tables to `out` and progress to stderr. Returns 0, or 1 when a cell failed.
int RunLedgerBench(const LedgerBenchOptions& options, std::ostream& out);

}  // namespace valet::bench

#endif  // VALET_BENCH_LEDGER_LEDGER_BENCH_H_
