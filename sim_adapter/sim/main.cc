// valet-sim: a headless simulator that speaks the dss protocol (see
// sim_adapter/README.md). Prints "valet-sim listening on HOST:PORT" once it
// accepts connections, and the stats line when it exits on SIGINT/SIGTERM.
#include <csignal>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "server/lot/lot_file.h"
#include "sim_adapter/net.h"
#include "sim_adapter/protocol.h"
#include "sim_adapter/sim/sim_server.h"
#include "sim_adapter/sim/spawn.h"
#include "sim_adapter/sim/world.h"

namespace {

valet::sim::SimServer* g_server = nullptr;

extern "C" void OnSignal(int) {
  if (g_server != nullptr) g_server->RequestStop();
}

int Fail(const std::string& message) {
  std::cerr << "valet-sim: " << message << std::endl;
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"valet-sim: headless dss-compatible simulator"};
  std::string listen = "127.0.0.1:54321";
  int robots = -1;
  double tick_ms = 100;
  double max_speed = 20;
  double watchdog_ms = 0;
  std::string lot_file;
  std::string spawn_vertices;
  std::string spawn_file;
  std::string reaction_log;
  app.add_option("--listen", listen, "HOST:PORT to listen on; port 0 picks a free one")
      ->capture_default_str();
  app.add_option("--robots", robots,
                 "number of robots (default: one per spawn entry, or 1)")
      ->check(CLI::Range(1, valet::dss::kMaxRobotsPerMessage));
  app.add_option("--tick-ms", tick_ms,
                 "wall-clock period of a tick; each tick is 100 ms of simulated time")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 60'000.0));
  app.add_option("--max-speed", max_speed, "wheel speed limit, arena units per second")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--watchdog-ms", watchdog_ms,
                 "stop a robot that got no command for this much simulated time (0: off)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  auto* lot_opt = app.add_option("--lot", lot_file, "lot file (TOML) to spawn robots on");
  auto* spawn_opt =
      app.add_option("--spawn", spawn_vertices, "V0,V1,...: robot i starts on vertex Vi")
          ->needs(lot_opt);
  lot_opt->needs(spawn_opt);
  app.add_option("--spawn-file", spawn_file, "file of `x y angle` lines, one per robot")
      ->excludes(lot_opt);
  app.add_option("--reaction-log", reaction_log,
                 "instrument (off by default): write each client's poses-to-set time here");
  CLI11_PARSE(app, argc, argv);

  auto endpoint = valet::net::ParseEndpoint(listen);
  if (!endpoint.ok()) return Fail(endpoint.status().message());

  valet::sim::WorldConfig config;
  config.max_speed = max_speed;
  config.watchdog_s = watchdog_ms / 1000;

  std::vector<valet::sim::Pose2> spawn;
  if (!spawn_file.empty()) {
    auto loaded = valet::sim::LoadSpawnFile(spawn_file);
    if (!loaded.ok()) return Fail(loaded.status().message());
    spawn = *loaded;
  } else if (!lot_file.empty()) {
    auto lot = valet::LoadLotFile(lot_file);
    if (!lot.ok()) return Fail(lot.status().message());
    auto ids = valet::sim::ParseVertexList(spawn_vertices);
    if (!ids.ok()) return Fail(ids.status().message());
    auto placed = valet::sim::SpawnOnLot(*lot, *ids);
    if (!placed.ok()) return Fail(placed.status().message());
    spawn = *placed;
  } else {
    const int count = robots > 0 ? robots : 1;
    spawn = valet::sim::DefaultSpawn(count, config.arena_size, 10);
    if (spawn.empty()) return Fail("--robots " + std::to_string(count) + " do not fit the arena");
  }
  if (robots > 0 && static_cast<size_t>(robots) != spawn.size()) {
    return Fail("--robots " + std::to_string(robots) + " but the spawn list places " +
                std::to_string(spawn.size()));
  }
  if (spawn.empty()) return Fail("the spawn list places no robot");

  auto world = valet::sim::World::Create(config, spawn);
  if (!world.ok()) return Fail(world.status().message());

  valet::sim::SimServerOptions options;
  options.listen = *endpoint;
  options.tick_period = std::chrono::microseconds(static_cast<int64_t>(tick_ms * 1000));
  if (!reaction_log.empty()) {
    auto log = valet::sim::ReactionLog::Open(reaction_log);
    if (!log.ok()) return Fail(log.status().message());
    options.reaction_log = std::move(log).value();
  }
  auto server = valet::sim::SimServer::Listen(options, std::move(world).value());
  if (!server.ok()) return Fail(server.status().message());

  g_server = server->get();
  struct sigaction action = {};
  action.sa_handler = OnSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  std::signal(SIGPIPE, SIG_IGN);

  std::cout << "valet-sim listening on " << (*server)->bound().ToString() << std::endl;
  (*server)->Run();
  if (options.reaction_log) options.reaction_log->Flush();
  std::cout << valet::dss::FormatStats((*server)->Stats()) << std::flush;
  g_server = nullptr;
  return 0;
}
