// valet-bench: whole-system benchmarks. Tables go to stdout (paste them into
// bench/README.md), progress to stderr. Benchmarks report; they never fail
// on timing — a non-zero exit means a cell could not run or saw errors.
#include <CLI/CLI.hpp>

#include <iostream>
#include <stdexcept>

#include "bench/ledger/ledger_bench.h"
#include "bench/support/bundled_lots.h"

namespace {

void AddLedger(CLI::App& app, valet::bench::LedgerBenchOptions& o, std::string& lots,
               std::string& sections) {
  auto* cmd = app.add_subcommand("ledger", "SQLite floor, in-process ledger, group commit, gRPC server");
  cmd->add_option("--seconds", o.seconds, "seconds per cell")->check(CLI::PositiveNumber);
  cmd->add_flag_callback("--quick", [&o] { o.seconds = 2.0; }, "2 s per cell (the default)");
  cmd->add_option("--dir", o.dir, "where the databases go (the floor is measured there too)");
  cmd->add_option("--lots", lots, "comma-separated lot names or .toml paths");
  cmd->add_option("--cars", o.cars, "concurrent cars (threads) per in-process cell")->delimiter(',');
  cmd->add_option("--lengths", o.lengths, "path lengths in vertices (default per lot)")->delimiter(',');
  cmd->add_option("--sections", sections, "comma-separated: floor,inprocess,group,grpc");
  cmd->add_option("--grpc-clients", o.grpc_clients, "clients per gRPC cell")->delimiter(',');
  cmd->add_option("--grpc-lot", o.grpc_lot, "lot for the gRPC and group-commit cells");
  cmd->add_option("--server", o.server_binary, "the valet-server binary");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"valet-bench: Valet's benchmarks (tables on stdout, progress on stderr)"};
  app.require_subcommand(1);

  valet::bench::LedgerBenchOptions ledger;
  ledger.dir = std::string(VALET_BENCH_BINARY_DIR) + "/tmp";
  ledger.server_binary = VALET_SERVER_BIN;
  std::string ledger_lots, ledger_sections;
  AddLedger(app, ledger, ledger_lots, ledger_sections);

  CLI11_PARSE(app, argc, argv);
  try {
    if (app.got_subcommand("ledger")) {
      if (!ledger_lots.empty()) ledger.lots = valet::bench::SplitList(ledger_lots);
      if (!ledger_sections.empty()) ledger.sections = valet::bench::SplitList(ledger_sections);
      ledger.group_lot = ledger.grpc_lot;
      return valet::bench::RunLedgerBench(ledger, std::cout);
    }
  } catch (const std::exception& e) {
    std::cerr << "valet-bench: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
