#include "bench/control/control_bench.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>

#include "bench/soak/live_lot.h"
#include "bench/soak/run_dir.h"
#include "bench/soak/traffic.h"
#include "bench/support/bundled_lots.h"
#include "bench/support/latency.h"
#include "bench/support/table.h"

namespace valet::bench {
namespace {

using namespace std::chrono_literals;
using json = nlohmann::json;

// Until the simulator has simulated `sim_s` seconds; false if it stopped answering.
bool WaitSim(LiveLot& lot, double sim_s) { return lot.WaitForSimSeconds(sim_s, 100ms); }

struct Cell {
  double tick_ms = 0;
  int cars = 0;
  LatencySummary summary;
  int64_t skipped = 0;  // samples whose set answered more than one poses line
  int64_t missions = 0;
  int64_t bad_lines = 0;
  bool ok = false;
  std::string exit_codes;
};

Cell RunCell(const ControlOptions& options, const std::vector<int>& spots, double tick_ms, int cars) {
  Cell cell;
  cell.tick_ms = tick_ms;
  cell.cars = cars;
  const std::string dir = MakeRunDir(options.dir, "control-" + std::to_string(cars));
  const std::string log = dir + "/reaction.log";
  int64_t first_tick = 0, last_tick = 0;
  {
    LiveLotOptions live;
    live.sim_binary = options.sim_binary;
    live.server_binary = options.server_binary;
    live.car_binary = options.car_binary;
    live.lot_file = LotFile(options.lot);
    live.dir = dir;
    live.spawn = PickSpawn(spots, cars, options.seed);
    live.tick_ms = tick_ms;
    live.reaction_log = log;
    LiveLot lot(std::move(live));
    Traffic traffic(&lot.admin(), spots, options.seed,
                    std::chrono::milliseconds(std::max<int64_t>(50, std::lround(tick_ms))));
    const double t0 = lot.SimSeconds().value_or(0) + options.warmup_sim_s;
    const double t1 = t0 + options.sim_seconds;
    bool ran = WaitSim(lot, t0);
    first_tick = std::llround(t0 * 10);
    ran = ran && WaitSim(lot, t1);
    last_tick = std::llround(t1 * 10);
    traffic.Stop();
    cell.missions = traffic.counts().completed;
    const ExitCodes codes = lot.ShutDown("valet-bench control: done", 60s);
    cell.exit_codes = codes.Describe();
    cell.ok = ran && codes.all_zero();
  }
  LatencySamples samples;
  for (const ReactionSample& s : ReadReactionLog(log, &cell.bad_lines)) {
    if (s.tick < first_tick || s.tick >= last_tick) continue;
    samples.Add(std::chrono::microseconds(s.us));
    if (s.poses > 1) ++cell.skipped;
  }
  cell.summary = samples.Summarize();
  std::cerr << "control: tick " << tick_ms << " ms, " << cars << " cars: " << cell.summary.count
            << " samples, p50 " << Fixed(cell.summary.p50_ms, 2) << " ms, p99 "
            << Fixed(cell.summary.p99_ms, 2) << " ms (" << cell.exit_codes << ")" << std::endl;
  return cell;
}

}  // namespace

std::vector<ReactionSample> ReadReactionLog(const std::string& path, int64_t* bad) {
  std::vector<ReactionSample> out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    ReactionSample s;
    if (fields >> s.tick >> s.robot >> s.us >> s.poses) {
      out.push_back(s);
    } else {
      ++*bad;
    }
  }
  return out;
}

int RunControlBench(const ControlOptions& options, std::ostream& out) {
  const Lot lot_model = LoadLot(options.lot);
  std::vector<int> spots;
  for (VertexId v : lot_model.WithRole(Role::kParking)) spots.push_back(static_cast<int>(v));
  std::vector<Cell> cells;
  for (double tick : options.tick_ms) {
    for (int cars : options.cars) cells.push_back(RunCell(options, spots, tick, cars));
  }
  out << "#### valet-bench control: poses → set reaction time at valet-sim, " << options.sim_seconds
      << " simulated s per cell after " << options.warmup_sim_s << " s of warm-up, lot "
      << options.lot << "\n\n";
  Table table({"tick ms", "speed-up", "cars", "samples", "p50 ms", "p99 ms", "max ms", "mean ms",
               "answered >1 poses", "missions", "exit"});
  bool all_ok = true;
  json report_cells = json::array();
  for (const Cell& c : cells) {
    all_ok = all_ok && c.ok && c.summary.count > 0;
    const double skipped_pct =
        c.summary.count ? 100.0 * static_cast<double>(c.skipped) / static_cast<double>(c.summary.count) : 0;
    table.Add({Fixed(c.tick_ms, 0), Fixed(100.0 / c.tick_ms, 1) + "x", std::to_string(c.cars),
               std::to_string(c.summary.count), Fixed(c.summary.p50_ms, 2), Fixed(c.summary.p99_ms, 2),
               Fixed(c.summary.max_ms, 2), Fixed(c.summary.mean_ms, 2), Fixed(skipped_pct, 2) + " %",
               std::to_string(c.missions), c.ok ? "ok" : "FAILED"});
    report_cells.push_back({{"tick_ms", c.tick_ms}, {"cars", c.cars}, {"samples", c.summary.count},
                            {"p50_ms", c.summary.p50_ms}, {"p99_ms", c.summary.p99_ms},
                            {"max_ms", c.summary.max_ms}, {"mean_ms", c.summary.mean_ms},
                            {"answered_more_than_one_poses", c.skipped}, {"missions", c.missions},
                            {"bad_lines", c.bad_lines}, {"ok", c.ok}, {"exit_codes", c.exit_codes}});
  }
  table.PrintMarkdown(out);
  if (!options.out.empty()) {
    json report = {{"bench", "control"}, {"command", options.command_line}, {"lot", options.lot},
                   {"sim_seconds", options.sim_seconds}, {"cells", report_cells}};
    std::ofstream(options.out) << report.dump(2) << "\n";
  }
  return all_ok ? 0 : 1;
}

}  // namespace valet::bench
