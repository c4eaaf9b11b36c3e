// A whole lot of real processes for the live benchmarks (soak, control):
// valet-sim with robots spawned on lot vertices, one valet-server, and one
// valet-car per robot, each logging to its own file in the run directory.
// Processes are spawned with ChildProcess (support/process.h);
// every wait is on an event with a deadline.
#ifndef VALET_BENCH_SOAK_LIVE_LOT_H_
#define VALET_BENCH_SOAK_LIVE_LOT_H_

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sim_adapter/protocol.h"
#include "support/process.h"
#include "valet/v1/admin.grpc.pb.h"

namespace valet::bench {

struct LiveLotOptions {
  std::string sim_binary;
  std::string server_binary;
  std::string car_binary;
  std::string lot_file;         // .toml
  std::string dir;              // run directory: logs, database, reaction log
  std::vector<int> spawn;       // robot i starts on vertex spawn[i]; car-i drives it
  double tick_ms = 25;          // valet-sim --tick-ms (each tick is 100 ms simulated)
  std::string dropoff = "operator";
  std::string reaction_log;     // valet-sim --reaction-log; empty: off
  std::string car_log_level = "info";
  std::string server_log_level = "info";
  std::chrono::milliseconds connect_deadline{180'000};  // every car connected by then
};

struct ExitCodes {
  std::optional<int> server;    // nullopt: did not exit in time (then killed)
  std::optional<int> sim;
  std::vector<std::optional<int>> cars;
  bool all_zero() const;
  std::string Describe() const;  // "server 0, sim 0, cars 50 × 0"
};

class LiveLot {
 public:
  // Starts everything and waits until every car has a session. Throws
  // std::runtime_error (naming the process and its log) when something does
  // not come up.
  explicit LiveLot(LiveLotOptions options);
  ~LiveLot();  // kills whatever is still running
  LiveLot(const LiveLot&) = delete;
  LiveLot& operator=(const LiveLot&) = delete;

  v1::Admin::Stub& admin() { return *admin_; }
  pid_t server_pid() const { return server_->pid(); }
  const std::string& db_file() const { return db_file_; }
  int car_count() const { return static_cast<int>(cars_.size()); }
  static std::string CarId(int robot) { return "car-" + std::to_string(robot); }

  // The simulator's `stats` (ticks simulated, contacts, closest approach).
  std::optional<dss::StatsReport> SimStats();
  // Simulated seconds so far (ticks × 0.1 s); nullopt when the sim did not answer.
  std::optional<double> SimSeconds();
  // Polls SimSeconds every `poll` until `sim_s` simulated seconds have
  // passed. False when the simulator stopped answering (20 polls in a row)
  // or `still_ok` (called once a poll, e.g. to sample the server) says false.
  bool WaitForSimSeconds(double sim_s, std::chrono::milliseconds poll,
                         const std::function<bool()>& still_ok = {});

  // Admin.Shutdown (ordered), then waits for valet-server and the cars to
  // exit by themselves, then stops valet-sim with SIGTERM. The exit codes.
  ExitCodes ShutDown(const std::string& reason, std::chrono::milliseconds deadline);

  // Every log file of the run: server, sim, cars (in that order).
  std::vector<std::string> LogFiles() const;
  const std::string& server_log() const { return server_log_; }
  const std::string& sim_log() const { return sim_log_; }

 private:
  LiveLotOptions options_;
  std::string db_file_;
  std::string server_log_;
  std::string sim_log_;
  std::vector<std::string> car_logs_;
  std::unique_ptr<support::ChildProcess> sim_;
  std::unique_ptr<support::ChildProcess> server_;
  std::vector<std::unique_ptr<support::ChildProcess>> cars_;
  uint16_t sim_port_ = 0;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::Admin::Stub> admin_;
};

// `count` distinct vertices from `candidates` (shuffled with `seed`):
// where the robots start. Throws when there are fewer candidates.
std::vector<int> PickSpawn(std::vector<int> candidates, int count, uint32_t seed);

// Deadline-bound unary Admin call: `call(context, reply)`.
template <typename Reply, typename Call>
grpc::Status AdminCall(Call call, Reply* reply,
                       std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + timeout);
  return call(&context, reply);
}

}  // namespace valet::bench

#endif  // VALET_BENCH_SOAK_LIVE_LOT_H_
