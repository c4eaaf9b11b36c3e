#include "bench/soak/soak_bench.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <iostream>
#include <optional>
#include <stdexcept>
#include <thread>
#include <vector>

#include "bench/soak/live_lot.h"
#include "bench/soak/log_scan.h"
#include "bench/soak/proc_sample.h"
#include "bench/soak/run_dir.h"
#include "bench/soak/traffic.h"
#include "bench/support/bundled_lots.h"
#include "bench/support/table.h"

namespace valet::bench {
namespace {

using namespace std::chrono_literals;
using json = nlohmann::json;
using SteadyClock = std::chrono::steady_clock;

struct Row {
  std::string label;
  ProcSample sample;
  int64_t missions = 0;
};

double Ratio(double end, double start) { return start > 0 ? end / start : std::nan(""); }

json StatsJson(const v1::GetStatsReply& s) {
  return {{"commits", s.commits()},         {"tasks", s.tasks()},
          {"failed_commits", s.failed_commits()}, {"cars", s.cars()},
          {"connected_cars", s.connected_cars()}, {"holds", s.holds()},
          {"active_grants", s.active_grants()},   {"waiting_requests", s.waiting_requests()},
          {"last_audit_seq", s.last_audit_seq()}, {"deadlocks", s.deadlocks()},
          {"uptime_ms", s.uptime_ms()}};
}

std::optional<v1::GetStatsReply> GetStats(LiveLot& lot) {
  v1::GetStatsReply reply;
  if (!AdminCall([&](grpc::ClientContext* c, v1::GetStatsReply* r) {
        return lot.admin().GetStats(c, {}, r);
      }, &reply).ok()) {
    return std::nullopt;
  }
  return reply;
}

// Waits (polling the simulator's tick count) until `sim_s` simulated seconds.
// False when the server died or the simulator stopped answering.
bool WaitSim(LiveLot& lot, double sim_s) {
  return lot.WaitForSimSeconds(sim_s, 250ms, [&lot] {
    return SampleProcess(lot.server_pid(), lot.db_file()).has_value();
  });
}

std::string MiB(int64_t kb) { return Fixed(static_cast<double>(kb) / 1024.0, 1); }
std::string KiB(int64_t bytes) { return Int(static_cast<double>(bytes) / 1024.0); }

void Progress(const Row& r, double wall_s) {
  std::cerr << "soak: " << r.label << " sim " << Int(r.sample.sim_s) << " s, wall " << Int(wall_s)
            << " s: rss " << MiB(r.sample.rss_kb) << " MiB, threads " << r.sample.threads << ", fds "
            << r.sample.fds << ", db " << KiB(r.sample.db_bytes) << " KiB, wal "
            << KiB(r.sample.wal_bytes) << " KiB, missions " << r.missions << std::endl;
}

void WriteCsv(const std::string& path, const std::vector<Row>& rows, double start_s) {
  std::ofstream out(path);
  out << "label,sim_s,wall_s,rss_kb,hwm_kb,threads,fds,db_bytes,wal_bytes,missions\n";
  for (const Row& r : rows) {
    const ProcSample& s = r.sample;
    out << r.label << ',' << s.sim_s - start_s << ',' << s.wall_s << ',' << s.rss_kb << ',' << s.hwm_kb << ','
        << s.threads << ',' << s.fds << ',' << s.db_bytes << ',' << s.wal_bytes << ',' << r.missions
        << '\n';
  }
}

}  // namespace

int RunSoakBench(const SoakOptions& options, std::ostream& out) {
  const Lot lot_model = LoadLot(options.lot);
  std::vector<int> spots;
  for (VertexId v : lot_model.WithRole(Role::kParking)) spots.push_back(static_cast<int>(v));
  const std::string dir = MakeRunDir(options.dir, "soak");
  std::cerr << "soak: " << options.cars << " cars on " << options.lot << " (" << spots.size()
            << " parking spots), " << options.sim_minutes << " simulated minutes at --tick-ms "
            << options.tick_ms << " (" << Fixed(100.0 / options.tick_ms, 1) << "x); logs in " << dir
            << std::endl;
  const auto wall_start = SteadyClock::now();
  auto wall_s = [&] { return std::chrono::duration<double>(SteadyClock::now() - wall_start).count(); };

  LiveLotOptions live;
  live.sim_binary = options.sim_binary;
  live.server_binary = options.server_binary;
  live.car_binary = options.car_binary;
  live.lot_file = LotFile(options.lot);
  live.dir = dir;
  live.spawn = PickSpawn(spots, options.cars, options.seed);
  live.tick_ms = options.tick_ms;
  LiveLot lot(std::move(live));
  std::cerr << "soak: " << options.cars << " cars connected after " << Int(wall_s()) << " s wall"
            << std::endl;
  // Rounds every 100 ms of simulated time, at least 50 ms of wall time apart.
  Traffic traffic(&lot.admin(), spots, options.seed,
                  std::chrono::milliseconds(std::max<int64_t>(50, std::lround(options.tick_ms))));

  std::vector<Row> rows;
  std::optional<v1::GetStatsReply> stats_start, stats_end;
  std::optional<dss::StatsReport> sim_end;
  bool completed = false;
  const auto sample = [&](const std::string& label) {
    auto s = SampleProcess(lot.server_pid(), lot.db_file());
    auto sim_s = lot.SimSeconds();
    if (!s || !sim_s) return false;
    s->sim_s = *sim_s;
    s->wall_s = wall_s();
    rows.push_back({label, *s, traffic.counts().completed});
    Progress(rows.back(), s->wall_s);
    return true;
  };
  const double t0 = lot.SimSeconds().value_or(0);
  const double start_s = t0 + options.warmup_sim_s;
  const double end_s = start_s + options.sim_minutes * 60;
  if (WaitSim(lot, start_s) && sample("start")) {
    stats_start = GetStats(lot);
    completed = true;
    for (double next = start_s + options.sample_sim_s; next < end_s - 1e-9 && completed;
         next += options.sample_sim_s) {
      completed = WaitSim(lot, next) && sample("sample");
    }
    completed = completed && WaitSim(lot, end_s) && sample("end");
    stats_end = GetStats(lot);
    sim_end = lot.SimStats();
  }
  traffic.Stop();
  const TrafficCounts counts = traffic.counts();
  const auto states = traffic.states();
  const auto scan_logs = [&lot] {
    LogScan scan;
    ScanLog(lot.server_log(), "server", scan);
    ScanLog(lot.sim_log(), "sim", scan);
    for (const std::string& f : lot.LogFiles()) {
      if (f != lot.server_log() && f != lot.sim_log()) ScanLog(f, "car", scan);
    }
    return scan;
  };
  // The ordered shutdown is announced at warning level by the server and by
  // every car: counted apart, so the run's own warnings stay visible.
  const LogScan run_scan = scan_logs();
  const ExitCodes codes = lot.ShutDown("valet-bench soak: done", 60s);
  const double total_wall_s = wall_s();
  const LogScan scan = scan_logs();
  const int64_t shutdown_warnings = scan.warnings - run_scan.warnings;

  // --- report
  out << "#### valet-bench soak: " << options.cars << " cars, " << options.sim_minutes
      << " simulated minutes on " << options.lot << ", --tick-ms " << options.tick_ms << " ("
      << Fixed(100.0 / options.tick_ms, 1) << "x), warm-up " << options.warmup_sim_s
      << " simulated s\n\n";
  Table table({"when", "sim s", "wall s", "RSS MiB", "HWM MiB", "threads", "fds", "db KiB", "wal KiB",
               "missions"});
  for (const Row& r : rows) {
    const ProcSample& s = r.sample;
    table.Add({r.label, Int(s.sim_s - start_s), Int(s.wall_s), MiB(s.rss_kb), MiB(s.hwm_kb),
               std::to_string(s.threads), std::to_string(s.fds), KiB(s.db_bytes), KiB(s.wal_bytes),
               std::to_string(r.missions)});
  }
  json ratios = json::object();
  bool flat = false;
  if (completed && rows.size() >= 2) {
    const ProcSample& a = rows.front().sample;
    const ProcSample& b = rows.back().sample;
    ratios = {{"rss", Ratio(b.rss_kb, a.rss_kb)},       {"hwm", Ratio(b.hwm_kb, a.hwm_kb)},
              {"threads", Ratio(b.threads, a.threads)}, {"fds", Ratio(b.fds, a.fds)},
              {"db", Ratio(b.db_bytes, a.db_bytes)},    {"wal", Ratio(b.wal_bytes, a.wal_bytes)}};
    table.Add({"end/start", "", "", Fixed(ratios["rss"], 2), Fixed(ratios["hwm"], 2),
               Fixed(ratios["threads"], 2), Fixed(ratios["fds"], 2), Fixed(ratios["db"], 2),
               a.wal_bytes > 0 ? Fixed(ratios["wal"], 2) : "-", ""});
    flat = ratios["rss"].get<double>() <= kFlatRss && ratios["threads"].get<double>() <= kFlatThreads &&
           ratios["fds"].get<double>() <= kFlatFds;
  }
  table.PrintMarkdown(out);
  const int64_t missions = rows.empty() ? 0 : rows.back().missions - rows.front().missions;
  out << "\nmissions completed between start and end: " << missions << " (" << counts.completed
      << " in all, warm-up included); SendCar accepted " << counts.sent << " (" << counts.sent_waiting
      << " queued first), refused " << counts.refused << "\n";
  for (const auto& [why, n] : counts.refusals) out << "  refused " << n << " × " << why << "\n";
  out << "cars at the end:";
  for (const auto& [state, n] : states) out << " " << state << " " << n;
  out << "\n";
  if (stats_start && stats_end) {
    Table stats({"Admin.GetStats", "commits", "tasks", "failed", "cars", "connected", "holds",
                 "grants", "waiting", "audit seq", "deadlocks", "uptime s"});
    for (const auto& [label, s] : {std::pair{"start", *stats_start}, std::pair{"end", *stats_end}}) {
      stats.Add({label, std::to_string(s.commits()), std::to_string(s.tasks()),
                 std::to_string(s.failed_commits()), std::to_string(s.cars()),
                 std::to_string(s.connected_cars()), std::to_string(s.holds()),
                 std::to_string(s.active_grants()), std::to_string(s.waiting_requests()),
                 std::to_string(s.last_audit_seq()), std::to_string(s.deadlocks()),
                 Int(static_cast<double>(s.uptime_ms()) / 1000.0)});
    }
    out << "\n";
    stats.PrintMarkdown(out);
  }
  if (sim_end) {
    out << "\nvalet-sim: " << sim_end->ticks << " ticks, " << sim_end->contacts
        << " contacts, closest robot centres " << Fixed(sim_end->min_distance, 2) << "\n";
  }
  out << "exit codes: " << codes.Describe() << "\n";
  out << "logs: " << scan.lines << " lines; until the shutdown " << run_scan.warnings << " warnings, "
      << run_scan.errors << " errors/critical; during the ordered shutdown " << shutdown_warnings
      << " warnings, " << scan.errors - run_scan.errors << " errors/critical (" << dir << ")\n";
  for (const auto& [key, f] : scan.distinct) {
    const auto before = run_scan.distinct.find(key);
    const int64_t n_before = before == run_scan.distinct.end() ? 0 : before->second.count;
    out << "  " << n_before << " + " << f.count - n_before << " at shutdown × [" << f.files << "] "
        << f.example << "\n";
  }
  const std::string verdict = std::string(completed ? "" : "INCOMPLETE ") + (flat ? "FLAT" : "NOT FLAT") +
                              " ERRORS " + std::to_string(scan.errors) + " WARNINGS " +
                              std::to_string(run_scan.warnings) + " (+" +
                              std::to_string(shutdown_warnings) + " at the ordered shutdown) EXIT " +
                              (codes.all_zero() ? "OK" : "FAILED");
  out << "wall time " << Int(total_wall_s) << " s\n";
  out << "verdict: " << verdict << "\n";

  if (!options.out.empty()) {
    if (options.out.size() > 4 && options.out.substr(options.out.size() - 4) == ".csv") {
      WriteCsv(options.out, rows, start_s);
    } else {
      json report = {{"bench", "soak"},
                     {"command", options.command_line},
                     {"cars", options.cars},
                     {"sim_minutes", options.sim_minutes},
                     {"tick_ms", options.tick_ms},
                     {"lot", options.lot},
                     {"run_dir", dir},
                     {"wall_s", total_wall_s},
                     {"completed", completed},
                     {"flat", flat},
                     {"verdict", verdict},
                     {"ratios", ratios},
                     {"missions_completed", missions},
                     {"traffic",
                      {{"sent", counts.sent}, {"sent_waiting", counts.sent_waiting},
                       {"completed", counts.completed}, {"refused", counts.refused},
                       {"refusals", counts.refusals}}},
                     {"logs",
                      {{"lines", scan.lines}, {"warnings", scan.warnings}, {"errors", scan.errors},
                       {"warnings_before_shutdown", run_scan.warnings},
                       {"errors_before_shutdown", run_scan.errors}}}};
      json samples = json::array();
      for (const Row& r : rows) {
        const ProcSample& s = r.sample;
        samples.push_back({{"label", r.label}, {"sim_s", s.sim_s - start_s}, {"wall_s", s.wall_s},
                           {"rss_kb", s.rss_kb}, {"hwm_kb", s.hwm_kb}, {"threads", s.threads},
                           {"fds", s.fds}, {"db_bytes", s.db_bytes}, {"wal_bytes", s.wal_bytes},
                           {"missions", r.missions}});
      }
      report["samples"] = samples;
      json distinct = json::array();
      for (const auto& [key, f] : scan.distinct) {
        distinct.push_back({{"level", f.level}, {"count", f.count}, {"files", f.files}, {"example", f.example}});
      }
      report["logs"]["distinct"] = distinct;
      if (stats_start) report["stats_start"] = StatsJson(*stats_start);
      if (stats_end) report["stats_end"] = StatsJson(*stats_end);
      if (sim_end) {
        report["sim"] = {{"ticks", sim_end->ticks}, {"contacts", sim_end->contacts},
                         {"min_distance", std::isfinite(sim_end->min_distance) ? sim_end->min_distance : -1}};
      }
      json cars = json::array();
      for (const auto& c : codes.cars) cars.push_back(c ? json(*c) : json(nullptr));
      report["exit_codes"] = {{"server", codes.server ? json(*codes.server) : json(nullptr)},
                              {"sim", codes.sim ? json(*codes.sim) : json(nullptr)},
                              {"cars", cars}};
      std::ofstream(options.out) << report.dump(2) << "\n";
    }
  }
  return completed && codes.all_zero() ? 0 : 1;
}

}  // namespace valet::bench
