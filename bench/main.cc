// valet-bench: whole-system benchmarks. Tables go to stdout (paste them into
// bench/README.md), progress to stderr. Benchmarks report; they never fail
// on timing — a non-zero exit means a cell could not run or saw errors.
#include <CLI/CLI.hpp>

#include <iostream>
#include <stdexcept>

#include "bench/control/control_bench.h"
#include "bench/fleet/fleet_bench.h"
#include "bench/ledger/ledger_bench.h"
#include "bench/lotday/lotday_bench.h"
#include "bench/soak/soak_bench.h"
#include "bench/support/bundled_lots.h"
#include "bench/swarm/swarm_bench.h"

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
  cmd->add_option("--db", o.pg_uri,
                  "postgresql://… : run every cell on fresh databases of this PostgreSQL server "
                  "(its user needs CREATEDB), beside its own commit floor");
}

void AddFleet(CLI::App& app, valet::bench::FleetBenchOptions& o, std::string& lots,
              std::string& strategies) {
  auto* cmd = app.add_subcommand("fleet", "discrete-event fleet model: Valet vs the paper's locking");
  cmd->add_option("--lots", lots, "comma-separated lot names or .toml paths");
  cmd->add_option("--cars", o.cars, "fleet sizes (capped by each lot's spots)")->delimiter(',');
  cmd->add_option("--strategies", strategies,
                  "valet,valet-pipelined,variant-4,csharp,semaphore,next-vertex");
  cmd->add_option("--missions", o.script.missions_per_car, "missions per car")->check(CLI::PositiveNumber);
  cmd->add_option("--seed", o.script.seed, "the mission script's seed");
  cmd->add_option("--speed", o.script.speed, "sim units per second")->check(CLI::PositiveNumber);
  cmd->add_option("--obstruction", o.script.obstruction_per_step, "chance of an obstruction per step");
  cmd->add_option("--tow-s", o.script.tow_s, "deadlock rescue time, simulated seconds");
  cmd->add_option("--svg", o.svg, "where the plot goes");
  cmd->add_option("--dir", o.dir, "scratch databases for the Valet ledger");
}

void AddLotday(CLI::App& app, valet::bench::LotdayOptions& o, std::string& lots, std::string& scenarios,
               std::string& policies) {
  auto* cmd = app.add_subcommand(
      "lotday", "a parking day in simulated time (real ledger, real manager): what customers wait, per pick-up policy");
  cmd->add_option("--lots", lots, "comma-separated lot names or .toml paths (default gen-200-3bays)");
  cmd->add_option("--cars", o.cars, "demand levels: day, expected drop-offs; rush, cars parked at the start")
      ->delimiter(',')
      ->check(CLI::PositiveNumber);
  cmd->add_option("--scenario", scenarios, "day, rush or day,rush (default both)");
  cmd->add_option("--policy", policies, "pick-up policies side by side: baseline,nearest (default both)");
  cmd->add_option("--hours", o.hours, "the day's length from 06:00")->check(CLI::PositiveNumber);
  cmd->add_option("--seed", o.seed, "the demand script's seed (the same script for every policy)");
  cmd->add_option("--speed", o.speed, "sim units per second; 0: the lot's max_wheel_speed")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--charge-rate", o.charge_per_hour, "battery fraction per hour on a charger")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--any-share", o.any_share, "share of pick-up requests for any car")->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--rush-rate", o.rush_per_hour, "rush: pick-up requests per hour")->check(CLI::PositiveNumber);
  cmd->add_option("--svg", o.svg, "where the plot goes (pick-up wait over the day, per policy)");
  cmd->add_option("--dir", o.dir, "scratch databases for the ledger");
}

void AddSoak(CLI::App& app, valet::bench::SoakOptions& o) {
  auto* cmd = app.add_subcommand("soak", "real processes for a long run: server memory, threads, fds, logs");
  cmd->add_option("--cars", o.cars, "valet-car processes")->check(CLI::PositiveNumber);
  cmd->add_option("--sim-minutes", o.sim_minutes, "simulated minutes measured (after warm-up)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--tick-ms", o.tick_ms, "valet-sim --tick-ms: wall ms per 100 ms simulated")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--sample-sim-s", o.sample_sim_s, "simulated seconds between samples")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--warmup-sim-s", o.warmup_sim_s, "simulated seconds of traffic before the start sample")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--lot", o.lot, "lot name (lots/NAME.toml) or .toml path");
  cmd->add_option("--out", o.out, "report file: .json (everything) or .csv (the samples)");
  cmd->add_option("--dir", o.dir, "the run directory (logs, database; kept) goes under it");
  cmd->add_option("--seed", o.seed, "spawn spots and mission targets");
  cmd->add_option("--server", o.server_binary, "the valet-server binary");
  cmd->add_option("--sim", o.sim_binary, "the valet-sim binary");
  cmd->add_option("--car", o.car_binary, "the valet-car binary");
}

void AddControl(CLI::App& app, valet::bench::ControlOptions& o) {
  auto* cmd = app.add_subcommand("control", "pose-to-command reaction time of valet-car, measured at valet-sim");
  cmd->add_option("--cars", o.cars, "car counts, one cell each")->delimiter(',')->check(CLI::PositiveNumber);
  cmd->add_option("--tick-ms", o.tick_ms, "valet-sim --tick-ms values, one cell each")
      ->delimiter(',')
      ->check(CLI::PositiveNumber);
  cmd->add_option("--sim-seconds", o.sim_seconds, "simulated seconds measured per cell")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--warmup-sim-s", o.warmup_sim_s, "simulated seconds before samples count")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--lot", o.lot, "lot name (lots/NAME.toml) or .toml path");
  cmd->add_option("--out", o.out, "JSON report file");
  cmd->add_option("--dir", o.dir, "the run directories (logs, reaction logs; kept) go under it");
  cmd->add_option("--seed", o.seed, "spawn spots and mission targets");
  cmd->add_option("--server", o.server_binary, "the valet-server binary");
  cmd->add_option("--sim", o.sim_binary, "the valet-sim binary");
  cmd->add_option("--car", o.car_binary, "the valet-car binary");
}

void AddSwarm(CLI::App& app, valet::bench::SwarmBenchOptions& o) {
  auto* cmd = app.add_subcommand("swarm", "N synthetic cars against one valet-server: its CPU, memory, threads, grant latency");
  cmd->add_option("--cars", o.cars, "car counts, one cell each")->delimiter(',')->check(CLI::PositiveNumber);
  cmd->add_option("--seconds", o.seconds, "seconds measured per cell")->check(CLI::PositiveNumber);
  cmd->add_option("--edge-seconds", o.edge_seconds, "how long a car drives one edge")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--in-step", o.in_step,
                "all cars tick at once (every 100 ms, all their calls arrive together); "
                "default: their ticks are spread over the 100 ms, as independent cars' are");
  cmd->add_option("--lot", o.lot,
                  "lot name (lots/NAME.toml) or .toml path with enough disjoint adjacent role "
                  "pairs; default: a generated lot of one private pair per car");
  cmd->add_option("--out", o.out, "also write the table to this file");
  cmd->add_option("--dir", o.dir, "scratch directory (databases, lots, server logs; removed)");
  cmd->add_option("--server", o.server_binary, "the valet-server binary");
}

std::string CommandLine(int argc, char** argv) {
  std::string out;
  for (int i = 0; i < argc; ++i) out += (i ? " " : "") + std::string(argv[i]);
  return out;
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

  valet::bench::FleetBenchOptions fleet;
  fleet.svg = std::string(VALET_BENCH_BINARY_DIR) + "/out/fleet.svg";
  fleet.dir = std::string(VALET_BENCH_BINARY_DIR) + "/tmp";
  std::string fleet_lots, fleet_strategies;
  AddFleet(app, fleet, fleet_lots, fleet_strategies);

  valet::bench::LotdayOptions lotday;
  lotday.svg = std::string(VALET_BENCH_BINARY_DIR) + "/out/lotday.svg";
  lotday.dir = std::string(VALET_BENCH_BINARY_DIR) + "/tmp";
  std::string lotday_lots, lotday_scenarios, lotday_policies;
  AddLotday(app, lotday, lotday_lots, lotday_scenarios, lotday_policies);

  valet::bench::SoakOptions soak;
  soak.dir = std::string(VALET_BENCH_BINARY_DIR) + "/tmp";
  soak.server_binary = VALET_SERVER_BIN;
  soak.sim_binary = VALET_SIM_BIN;
  soak.car_binary = VALET_CAR_BIN;
  AddSoak(app, soak);

  valet::bench::ControlOptions control;
  control.dir = soak.dir;
  control.server_binary = VALET_SERVER_BIN;
  control.sim_binary = VALET_SIM_BIN;
  control.car_binary = VALET_CAR_BIN;
  AddControl(app, control);

  valet::bench::SwarmBenchOptions swarm;
  swarm.dir = soak.dir;
  swarm.server_binary = VALET_SERVER_BIN;
  AddSwarm(app, swarm);

  CLI11_PARSE(app, argc, argv);
  try {
    if (app.got_subcommand("ledger")) {
      if (!ledger_lots.empty()) ledger.lots = valet::bench::SplitList(ledger_lots);
      if (!ledger_sections.empty()) ledger.sections = valet::bench::SplitList(ledger_sections);
      ledger.group_lot = ledger.grpc_lot;
      return valet::bench::RunLedgerBench(ledger, std::cout);
    }
    if (app.got_subcommand("fleet")) {
      if (!fleet_lots.empty()) fleet.lots = valet::bench::SplitList(fleet_lots);
      if (!fleet_strategies.empty()) fleet.strategies = valet::bench::SplitList(fleet_strategies);
      return valet::bench::RunFleetBench(fleet, std::cout);
    }
    if (app.got_subcommand("lotday")) {
      if (!lotday_lots.empty()) lotday.lots = valet::bench::SplitList(lotday_lots);
      if (!lotday_scenarios.empty()) lotday.scenarios = valet::bench::SplitList(lotday_scenarios);
      if (!lotday_policies.empty()) lotday.policies = valet::bench::SplitList(lotday_policies);
      return valet::bench::RunLotdayBench(lotday, std::cout);
    }
    if (app.got_subcommand("soak")) {
      soak.command_line = CommandLine(argc, argv);
      return valet::bench::RunSoakBench(soak, std::cout);
    }
    if (app.got_subcommand("swarm")) return valet::bench::RunSwarmBench(swarm, std::cout);
    if (app.got_subcommand("control")) {
      control.command_line = CommandLine(argc, argv);
      return valet::bench::RunControlBench(control, std::cout);
    }
  } catch (const std::exception& e) {
    std::cerr << "valet-bench: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
