#include "bench/soak/live_lot.h"

#include <signal.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "support/sim_client.h"

namespace valet::bench {
namespace {

using namespace std::chrono_literals;
using SteadyClock = std::chrono::steady_clock;

std::string Tail(const std::string& file, std::size_t n = 2000) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  const std::string all = s.str();
  return all.size() > n ? all.substr(all.size() - n) : all;
}

std::unique_ptr<support::ChildProcess> Spawn(support::ChildProcess::Options options) {
  std::string why;
  const std::string what = options.binary;
  auto child = support::ChildProcess::Start(std::move(options), &why);
  if (!child) throw std::runtime_error(what + " did not start: " + why);
  return child;
}

std::string Join(const std::vector<int>& ids) {
  std::string out;
  for (int id : ids) out += (out.empty() ? "" : ",") + std::to_string(id);
  return out;
}

}  // namespace

bool ExitCodes::all_zero() const {
  if (server != 0 || sim != 0) return false;
  return std::all_of(cars.begin(), cars.end(), [](const auto& c) { return c == 0; });
}

std::string ExitCodes::Describe() const {
  auto code = [](const std::optional<int>& c) { return c ? std::to_string(*c) : "none (killed)"; };
  std::map<std::string, int> cars_by_code;
  for (const auto& c : cars) ++cars_by_code[code(c)];
  std::string out = "server " + code(server) + ", sim " + code(sim) + ", cars";
  for (const auto& [c, n] : cars_by_code) out += " " + std::to_string(n) + " × " + c;
  return out;
}

std::vector<int> PickSpawn(std::vector<int> candidates, int count, uint32_t seed) {
  if (static_cast<int>(candidates.size()) < count) {
    throw std::runtime_error("the lot has " + std::to_string(candidates.size()) +
                             " parking spots for " + std::to_string(count) + " cars");
  }
  std::mt19937 rng(seed);
  std::shuffle(candidates.begin(), candidates.end(), rng);
  candidates.resize(static_cast<std::size_t>(count));
  return candidates;
}

LiveLot::LiveLot(LiveLotOptions options) : options_(std::move(options)) {
  db_file_ = options_.dir + "/valet.db";
  server_log_ = options_.dir + "/valet-server.log";
  sim_log_ = options_.dir + "/valet-sim.log";
  std::vector<std::string> sim_args = {"--listen", "127.0.0.1:0", "--lot", options_.lot_file,
                                       "--spawn", Join(options_.spawn), "--tick-ms",
                                       std::to_string(options_.tick_ms)};
  if (!options_.reaction_log.empty()) {
    sim_args.insert(sim_args.end(), {"--reaction-log", options_.reaction_log});
  }
  sim_ = Spawn({.binary = options_.sim_binary, .args = sim_args, .log = sim_log_,
                .listening_prefix = "valet-sim listening on "});
  sim_port_ = static_cast<uint16_t>(std::stoi(sim_->address().substr(sim_->address().rfind(':') + 1)));
  server_ = Spawn({.binary = options_.server_binary,
                   .args = {"--listen", "127.0.0.1:0", "--db", db_file_, "--lot", options_.lot_file,
                            "--dropoff", options_.dropoff, "--log-level", options_.server_log_level},
                   .log = server_log_,
                   .listening_prefix = "valet-server listening on "});
  channel_ = grpc::CreateChannel(server_->address(), grpc::InsecureChannelCredentials());
  admin_ = v1::Admin::NewStub(channel_);
  for (std::size_t robot = 0; robot < options_.spawn.size(); ++robot) {
    const std::string id = CarId(static_cast<int>(robot));
    car_logs_.push_back(options_.dir + "/" + id + ".log");
    // valet-car logs to stderr, which goes to its log file.
    cars_.push_back(Spawn({.binary = options_.car_binary,
                           .args = {"--server", server_->address(), "--sim", sim_->address(),
                                    "--robot", std::to_string(robot), "--car", id,
                                    "--log-level", options_.car_log_level},
                           .log = car_logs_.back(),
                           .listening_prefix = ""}));
  }
  // Every car connected: a session, not lost.
  const auto until = SteadyClock::now() + options_.connect_deadline;
  int connected = 0;
  while (SteadyClock::now() < until) {
    v1::ListCarsReply reply;
    if (AdminCall([&](grpc::ClientContext* c, v1::ListCarsReply* r) {
          return admin_->ListCars(c, {}, r);
        }, &reply).ok()) {
      connected = static_cast<int>(std::count_if(reply.cars().begin(), reply.cars().end(), [](const auto& c) {
        return !c.session_id().empty() && c.state() != v1::CAR_LOST;
      }));
      if (connected == car_count()) return;
    }
    for (std::size_t i = 0; i < cars_.size(); ++i) {
      if (!cars_[i]->Alive()) {
        throw std::runtime_error(CarId(static_cast<int>(i)) + " exited while connecting; its log:\n" +
                                 Tail(car_logs_[i]));
      }
    }
    std::this_thread::sleep_for(200ms);  // polling the server for the connections
  }
  throw std::runtime_error(std::to_string(connected) + " of " + std::to_string(car_count()) +
                           " cars connected before the deadline; server log:\n" + Tail(server_log_));
}

LiveLot::~LiveLot() = default;

std::optional<dss::StatsReport> LiveLot::SimStats() {
  // A fresh connection per question: a connection kept open between
  // questions would not read its poses, and the simulator would warn.
  auto client = support::SimClient::Connect(sim_port_);
  if (!client || !client->Send("stats\n")) return std::nullopt;
  return client->NextStats(10s);
}

std::optional<double> LiveLot::SimSeconds() {
  auto stats = SimStats();
  if (!stats) return std::nullopt;
  return static_cast<double>(stats->ticks) * 0.1;
}

bool LiveLot::WaitForSimSeconds(double sim_s, std::chrono::milliseconds poll,
                                const std::function<bool()>& still_ok) {
  int silent = 0;
  while (true) {
    auto now = SimSeconds();
    if (now && *now >= sim_s) return true;
    silent = now ? 0 : silent + 1;
    if (silent > 20) return false;
    if (still_ok && !still_ok()) return false;
    std::this_thread::sleep_for(poll);  // polling simulated time
  }
}

ExitCodes LiveLot::ShutDown(const std::string& reason, std::chrono::milliseconds deadline) {
  ExitCodes codes;
  v1::ShutdownRequest request;
  request.set_reason(reason);
  v1::ShutdownReply reply;
  const grpc::Status shutdown = AdminCall([&](grpc::ClientContext* c, v1::ShutdownReply* r) {
    return admin_->Shutdown(c, request, r);
  }, &reply);
  const auto until = SteadyClock::now() + deadline;
  auto left = [&] {
    return std::max(0ms, std::chrono::duration_cast<std::chrono::milliseconds>(until - SteadyClock::now()));
  };
  // Refused when the lot already shut itself down (an obstruction timeout):
  // the processes are then on their way out, or gone, all the same.
  (void)shutdown;
  codes.server = server_->Wait(left());
  for (auto& car : cars_) codes.cars.push_back(car->Wait(left()));
  // Whatever did not exit by itself is stopped; its code stays "none".
  if (server_->Alive()) server_->Stop(SIGKILL, 10s);
  for (auto& car : cars_) {
    if (car->Alive()) car->Stop(SIGKILL, 10s);
  }
  codes.sim = sim_->Stop(SIGTERM, 10s);
  return codes;
}

std::vector<std::string> LiveLot::LogFiles() const {
  std::vector<std::string> out = {server_log_, sim_log_};
  out.insert(out.end(), car_logs_.begin(), car_logs_.end());
  return out;
}

}  // namespace valet::bench
