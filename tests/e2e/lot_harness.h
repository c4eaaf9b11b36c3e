// End-to-end harness: a whole lot with real processes — valet-sim, one
// valet-server and one valet-car per robot — on seed-16 at accelerated ticks.
// The test sees what an operator sees (Admin calls, WatchEvents) and what
// the simulator sees (poses, stats); the simulator's test extensions stand
// in for people (users driving cars on and off, obstacles on the lane).
//
// Every wait is on an event with a deadline (kLong); nothing sleeps to
// synchronise. TearDown checks safety for every test: minimum pairwise
// robot distance at least two radii, no contacts, and the audit log replayed
// from empty with no invariant broken (no vertex ever held twice).
#ifndef VALET_TESTS_E2E_LOT_HARNESS_H_
#define VALET_TESTS_E2E_LOT_HARNESS_H_

#include <gtest/gtest.h>
#include <grpcpp/grpcpp.h>

#include <condition_variable>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "server/domain/records.h"
#include "tests/sim_adapter/sim_process.h"
#include "tests/support/process.h"
#include "tests/support/temp_dir.h"
#include "valet/v1/admin.grpc.pb.h"

namespace valet::testing {

// Only a failing test waits this long; a loaded 2-core machine stays far below.
inline constexpr std::chrono::seconds kLong{45};
inline constexpr double kTwoRobotRadii = 7.4;

// Every WatchEvents event since the harness subscribed, kept in order.
class EventLog {
 public:
  // `token`: the operator's bearer token; empty: none.
  EventLog(v1::Admin::Stub* admin, const std::string& token = "");
  ~EventLog();
  // Waits until an audit row satisfying `match` is in the log (also one seen
  // before the call); returns it.
  std::optional<v1::AuditEvent> WaitAudit(const std::function<bool(const v1::AuditEvent&)>& match,
                                          std::chrono::milliseconds timeout = kLong);
  std::optional<v1::AuditEvent> WaitAudit(const std::string& kind, const std::string& car,
                                          std::chrono::milliseconds timeout = kLong);
  std::vector<v1::AuditEvent> Audit() const;
  std::vector<v1::Event> Events() const;
  std::string Describe() const;  // the audit rows, one a line, for failure messages

 private:
  void Run();
  grpc::ClientContext context_;
  std::unique_ptr<grpc::ClientReader<v1::Event>> reader_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::vector<v1::Event> events_;
  bool ended_ = false;
  std::thread thread_;
};

struct CarSpec {
  std::string car_id;
  double battery = 0.8;
};

class LotHarness : public ::testing::Test {
 protected:
  struct Options {
    std::string dropoff = "operator";     // the server's --dropoff
    std::string lot = "seed-16";           // a bundled lot (lots/NAME.toml and .graph)
    double obstruction_timeout_s = 10;     // written into the lot's copy
    std::string shutdown_deadline_ms = "8000";
    std::string tick_ms = "25";            // 100 ms of simulated time per tick: 4x
    // The robot's own motor watchdog (simulated ms; 0 off): a crashed car
    // process must not leave its robot driving into the wall.
    std::string watchdog_ms = "0";
    // The lot on PostgreSQL (a postgresql:// URI) with `standbys` more
    // valet-servers on it (docs/operating.md, "High availability"); cars
    // and the harness's Admin channel then name every server. Empty: a
    // SQLite file in the test's directory, one server.
    std::string db{};
    int standbys = 0;
    std::string lease_ms = "1000";
    // Not empty: valet-server runs with --operator-tokens holding it, and
    // every Admin call of the harness carries it.
    std::string operator_token = "";
  };
  // `spawn` holds each robot's (x, y, angle); robot i is car-i unless a car
  // is started under another name.
  void StartLot(const std::vector<std::array<double, 3>>& spawn, Options options);
  // Whether the lot runs pipelined grants (rules.h F1-F5, the default) or,
  // with VALET_E2E_PIPELINING=false, whole-path grants.
  static bool Pipelined();
  void StartLot(const std::vector<std::array<double, 3>>& spawn) { StartLot(spawn, Options{}); }
  void TearDown() override;

  // A valet-car for `robot`; waits until the server has it connected.
  void StartCar(int robot, const CarSpec& car);
  ChildProcess* CarProcess(const std::string& car_id) { return cars_[car_id].get(); }
  // A valet-car for `robot` that the test owns, not waited for (e.g. a second
  // process claiming a car); `log` gets its log file's path.
  std::unique_ptr<ChildProcess> LaunchCar(int robot, const CarSpec& car, std::string* log);
  void KillCar(const std::string& car_id);  // SIGKILL, as a crash
  // SIGKILLs the active valet-server (standbys only), waits until a standby
  // serves, and restarts the killed one as a standby on its address. The
  // time from the kill to the new active's listening line goes to `took`.
  void FailOver(std::chrono::milliseconds* took = nullptr);

  // Simulator test extensions.
  // Returns once valet-sim lists the robot within `within` of (x, y): a
  // robot placed while driving moves on for a tick before its car reacts.
  void Place(int robot, double x, double y, double angle_rad, double within = 0.5);
  // Waits until `robot` has not moved for `ticks` consecutive poses.
  bool RobotAtRest(int robot, int ticks = 8);
  void Obstacle(double x, double y);
  void ObstacleOff();
  std::optional<dss::StatsReport> SimStats();
  std::optional<dss::Poses> LatestPoses();
  // Kills valet-sim (SIGKILL, as a crash) and starts a new one on the same
  // port with robots spawned at `spawn`: the cars' links reconnect to it.
  void RestartSim(const std::vector<std::array<double, 3>>& spawn);

  // Admin.
  std::optional<v1::CarInfo> FindCar(const std::string& id);
  std::map<std::string, v1::CarInfo> Cars();
  grpc::Status SendCar(const std::string& car, int target, v1::SendCarReply* reply = nullptr);
  grpc::Status RequestPickup(const std::string& car, v1::RequestPickupReply* reply = nullptr);
  grpc::Status Shutdown(const std::string& reason);
  grpc::Status ResyncCar(const std::string& car, int vertex, const std::string& reason,
                         v1::ResyncCarReply* reply = nullptr);
  grpc::Status BlockVertex(int vertex, const std::string& reason);
  grpc::Status UnblockVertex(int vertex, const std::string& reason);
  // Polls ListCars until `done` holds for the car.
  bool CarEventually(const std::string& id, const std::function<bool(const v1::CarInfo&)>& done,
                     std::chrono::milliseconds timeout = kLong);
  // The car stands on `vertex` with no grant and holds only it.
  bool RestsAt(const std::string& id, int vertex);
  // Waits for valet-server to exit by itself; its exit code.
  std::optional<int> WaitServerExit(std::chrono::milliseconds timeout = kLong);

  // The last audit row of `kind` in the database (read-only; any time).
  std::optional<AuditRecord> DbAudit(const std::string& kind);

  std::string Logs() const;  // server log tail and the audit rows
  const std::string& lot_file() const { return lot_file_; }
  // valet-server's HOST:PORT, for tests that open their own Admin or Fleet clients.
  const std::string& server_address() const { return server_->address(); }
  const std::string& db_file() const { return db_file_; }  // the --db value (a path or a URI)
  EventLog& events() { return *events_; }
  // valet-sim's port, for tests that watch its poses themselves.
  uint16_t sim_port() const { return sim_port_; }

  TempDir dir_;

 private:
  void Connect();
  void StartSim(const std::vector<std::array<double, 3>>& spawn, const std::string& listen);
  Options options_;
  int sim_starts_ = 0;
  std::string lot_file_;
  std::string db_file_;
  std::string tokens_file_;  // --operator-tokens, when Options::operator_token is set
  std::unique_ptr<ChildProcess> sim_;
  std::unique_ptr<ChildProcess> server_;
  std::vector<std::unique_ptr<ChildProcess>> standbys_;
  std::string server_list_;  // what cars get as --server
  std::vector<std::string> ServerArgs(const std::string& listen) const;
  std::map<std::string, std::unique_ptr<ChildProcess>> cars_;
  std::map<std::string, int> car_robot_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::Admin::Stub> admin_;
  std::unique_ptr<EventLog> events_;
  uint16_t sim_port_ = 0;
  std::optional<SimClient> sim_control_;
  int car_starts_ = 0;
  int failovers_ = 0;
};

// seed-16 vertex positions (lots/seed-16.graph), for placing robots.
std::array<double, 3> OnVertex(int vertex, double angle_rad = 0);
// Off the lot: robot slot `i` along the bottom wall, more than the IR range
// from every lane.
std::array<double, 3> OffLot(int i);

}  // namespace valet::testing

#endif  // VALET_TESTS_E2E_LOT_HARNESS_H_
