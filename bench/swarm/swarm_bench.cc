#include "bench/swarm/swarm_bench.h"

#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "bench/ledger/sqlite_floor.h"
#include "bench/support/bundled_lots.h"
#include "bench/support/latency.h"
#include "bench/support/scratch_dir.h"
#include "bench/support/table.h"
#include "bench/swarm/health_probe.h"
#include "bench/swarm/pair_lot.h"
#include "bench/swarm/server_stats.h"
#include "support/process.h"
#include "support/swarm.h"

namespace valet::bench {
namespace {

using std::chrono::milliseconds;
constexpr milliseconds kSampleEvery{500};
constexpr milliseconds kWelcomeTimeout{180'000};

// Each car keeps a stream and a few calls open, and the server a socket per
// channel: 5,000 cars need more descriptors than the usual soft limit of
// 1,024. The server child inherits the raised limit.
void RaiseFileLimit() {
  rlimit limit{};
  if (getrlimit(RLIMIT_NOFILE, &limit) != 0 || limit.rlim_cur >= limit.rlim_max) return;
  const rlim_t was = limit.rlim_cur;
  limit.rlim_cur = limit.rlim_max;
  if (setrlimit(RLIMIT_NOFILE, &limit) == 0) {
    std::cerr << "swarm: RLIMIT_NOFILE raised from " << was << " to " << limit.rlim_max << "\n";
  }
}

// Every car's legs: there and back between the two vertices of its pair.
std::vector<std::vector<support::DriveSwarm::Leg>> Legs(const std::vector<VertexPair>& pairs, int cars) {
  std::vector<std::vector<support::DriveSwarm::Leg>> legs;
  for (int i = 0; i < cars; ++i) {
    const auto [a, b] = pairs[static_cast<std::size_t>(i)];
    legs.push_back({{a, b}, {b, a}});
  }
  return legs;
}

struct Cell {
  int cars = 0;
  double cpu_cores = 0;
  double rss_mib = 0;
  int max_threads = 0;
  LatencySummary grant;
  LatencySummary health;       // HealthProbe's calls: the floor under a grant
  double runq_wait_cores = 0;  // the server's threads, ready but waiting for a CPU
  double reports_per_s = 0;
  long errors = 0;
};

Cell RunCell(const SwarmBenchOptions& options, ScratchDir& scratch, int cars) {
  Cell cell;
  cell.cars = cars;
  const std::string dir = scratch.path().string();
  const std::string lot_file = options.lot.empty() ? WritePairLot(dir, cars) : LotFile(options.lot);
  const std::vector<VertexPair> pairs = DisjointRolePairs(LoadLot(lot_file));
  if (static_cast<int>(pairs.size()) < cars) {
    throw std::runtime_error(lot_file + " has " + std::to_string(pairs.size()) +
                             " disjoint pairs of adjacent vertices with a role; " +
                             std::to_string(cars) + " cars need one each");
  }
  std::string why;
  const std::string log = dir + "/server-" + std::to_string(cars) + ".log";
  auto server = support::ChildProcess::Start(
      {.binary = options.server_binary,
       .args = {"--listen", "127.0.0.1:0", "--db", scratch.Fresh("swarm-" + std::to_string(cars)),
                "--lot", lot_file, "--log-level", "warn"},
       .log = log,
       .listening_prefix = "valet-server listening on "},
      &why);
  if (!server) throw std::runtime_error("valet-server did not come up: " + why);
  std::cerr << "swarm: " << cars << " cars: valet-server pid " << server->pid() << " on " << lot_file << "\n";
  const pid_t pid = server->pid();

  support::DriveSwarm::Options swarm_options;
  swarm_options.address = server->address();
  swarm_options.cars = cars;
  swarm_options.prefix = "car-";
  for (int i = 0; i < cars; ++i) swarm_options.vertices.push_back(pairs[static_cast<std::size_t>(i)].first);
  swarm_options.legs = Legs(pairs, cars);
  swarm_options.edge_time = milliseconds(static_cast<long>(options.edge_seconds * 1000));
  swarm_options.in_step = options.in_step;
  auto swarm = std::make_unique<support::DriveSwarm>(swarm_options);
  if (!swarm->Start()) throw std::runtime_error("swarm: " + swarm->why());
  auto& counts = swarm->counts();

  // Connect: every car welcomed (or the timeout), progress once a second.
  const auto connect_until = Clock::now() + kWelcomeTimeout;
  int max_threads = 0;
  while (!swarm->Await(counts.welcomed, cars, milliseconds(1000)) && Clock::now() < connect_until) {
    std::cerr << "swarm: " << cars << " cars: " << counts.welcomed << " welcomed\r" << std::flush;
    if (auto s = ReadServerStats(pid)) max_threads = std::max(max_threads, s->threads);
  }
  std::cerr << "swarm: " << cars << " cars: " << counts.welcomed << " welcomed, driving for "
            << options.seconds << " s\n";

  // Measure: from the first leg on, for `seconds`.
  const auto before = ReadServerStats(pid);
  if (!before) throw std::runtime_error("valet-server (pid " + std::to_string(pid) + ") is gone");
  const auto client_before = ReadServerStats(getpid());
  const long reports_before = swarm->reports();
  const auto start = Clock::now();
  swarm->StartDriving();
  HealthProbe probe(server->address(), milliseconds(10));
  const auto until = start + std::chrono::duration_cast<Clock::duration>(
                                 std::chrono::duration<double>(options.seconds));
  std::optional<ServerStats> last = before;
  int tick = 0;
  while (Clock::now() < until) {
    std::this_thread::sleep_for(std::min<Clock::duration>(kSampleEvery, until - Clock::now()));
    if (auto s = ReadServerStats(pid)) {
      last = s;
      max_threads = std::max(max_threads, s->threads);
    }
    if (++tick % 2 == 0) {
      std::cerr << "swarm: " << cars << " cars: " << Fixed(Seconds(Clock::now() - start), 0) << " s, "
                << counts.granted << " grants, " << counts.errors << " errors\r" << std::flush;
    }
  }
  const LatencySamples health = probe.Stop();
  const double wall_s = Seconds(Clock::now() - start);
  const auto after = ReadServerStats(pid);
  // The cars share this process's CPU with nothing else: say how busy it
  // was, so a saturated client is not mistaken for a slow server.
  if (const auto client_after = ReadServerStats(getpid()); client_before && client_after) {
    std::cerr << "\nswarm: " << cars << " cars: valet-bench (the cars) used "
              << Fixed(static_cast<double>(client_after->cpu_ticks - client_before->cpu_ticks) /
                           static_cast<double>(sysconf(_SC_CLK_TCK)) / wall_s, 2)
              << " cores, " << client_after->threads << " threads";
  }
  const long reports = swarm->reports() - reports_before;
  LatencySamples grants;
  std::vector<std::string> samples;
  {
    std::lock_guard lock(counts.mu);
    for (std::int64_t ns : counts.grant_ns) grants.Add(std::chrono::nanoseconds(ns));
    samples = counts.error_samples;
  }
  // Cars never welcomed count as errors too: their hello went unanswered.
  cell.errors = counts.errors.load() + (cars - counts.welcomed.load());
  std::cerr << "\n";
  for (const std::string& s : samples) std::cerr << "swarm: error: " << s << "\n";

  if (after) last = after;
  cell.cpu_cores = static_cast<double>(last->cpu_ticks - before->cpu_ticks) /
                   static_cast<double>(sysconf(_SC_CLK_TCK)) / wall_s;
  cell.rss_mib = static_cast<double>(last->rss_kb) / 1024.0;
  cell.max_threads = std::max(max_threads, last->threads);
  cell.grant = grants.Summarize();
  cell.health = health.Summarize();
  cell.runq_wait_cores =
      static_cast<double>(last->runq_wait_ns - before->runq_wait_ns) / 1e9 / wall_s;
  if (probe.failures() > 0) {
    std::cerr << "swarm: " << cars << " cars: " << probe.failures() << " health checks failed\n";
    cell.errors += probe.failures();
  }
  cell.reports_per_s = static_cast<double>(reports) / wall_s;
  swarm.reset();  // every call and stream ended before the server goes
  server->Stop(SIGTERM, milliseconds(15'000));
  return cell;
}

}  // namespace

int RunSwarmBench(const SwarmBenchOptions& options, std::ostream& out) {
  RaiseFileLimit();
  std::filesystem::create_directories(options.dir);
  ScratchDir scratch(options.dir);
  std::cerr << "swarm: the disk's commit floor (2 s)\n";
  const FloorResult floor = MeasureSqliteFloor(scratch.Fresh("floor"), std::chrono::seconds(2));
  std::ostringstream text;
  text
      << "SQLite commit on this disk (WAL, synchronous=FULL): p50 " << Fixed(floor.commit.p50_ms, 2)
      << " ms, p99 " << Fixed(floor.commit.p99_ms, 2) << " ms (" << Int(floor.commits_per_s)
      << " commits/s); the goal is grant p99 under 3x that, " << Fixed(3 * floor.commit.p99_ms, 2)
      << " ms.\n"
      << (options.in_step
              ? "The cars tick in step: every 100 ms all their calls arrive at once.\n"
              : "The cars' ticks are spread over each 100 ms (--in-step: all at once).\n")
      << "health: a grpc.health.v1 Check every 10 ms on a channel of its own, which does no ledger "
         "work: the round trip any call has under the same load. cpu wait: the time the server's "
         "threads were ready to run but waited for a CPU, in cores (/proc schedstat).\n\n";
  Table table({"cars", "server cpu cores", "rss MiB", "threads", "grant p50 ms", "grant p99 ms",
               "max ms", "reports/s", "errors", "health p50 ms", "health p99 ms",
               "cpu wait cores"});
  int rc = 0;
  for (int cars : options.cars) {
    try {
      const Cell c = RunCell(options, scratch, cars);
      table.Add({Int(c.cars), Fixed(c.cpu_cores, 2), Fixed(c.rss_mib, 0), Int(c.max_threads),
                 Fixed(c.grant.p50_ms, 2), Fixed(c.grant.p99_ms, 2), Fixed(c.grant.max_ms, 1),
                 Int(c.reports_per_s), Int(static_cast<double>(c.errors)),
                 Fixed(c.health.p50_ms, 2), Fixed(c.health.p99_ms, 2),
                 Fixed(c.runq_wait_cores, 2)});
      if (c.errors > 0) rc = 1;
    } catch (const std::exception& e) {
      std::cerr << "swarm: " << cars << " cars: " << e.what() << "\n";
      table.Add({Int(cars), "-", "-", "-", "-", "-", "-", "-", "did not run", "-", "-", "-"});
      rc = 1;
    }
  }
  table.PrintMarkdown(text);
  out << text.str();
  if (!options.out.empty()) {
    std::ofstream file(options.out);
    file << text.str();
    if (!file.flush()) {
      std::cerr << "swarm: cannot write " << options.out << "\n";
      rc = 1;
    }
  }
  return rc;
}

}  // namespace valet::bench
