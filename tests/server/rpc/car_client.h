// A test car: one Fleet.Drive stream (hello → welcome, then reports) with a
// reader thread that collects the server's commands, plus the unary Fleet
// calls made with this car's session.
#ifndef VALET_TESTS_SERVER_RPC_CAR_CLIENT_H_
#define VALET_TESTS_SERVER_RPC_CAR_CLIENT_H_

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "valet/v1/fleet.grpc.pb.h"

namespace valet::testing {

using namespace std::chrono_literals;

class CarClient {
 public:
  CarClient(std::shared_ptr<grpc::Channel> channel, std::string car_id);
  ~CarClient();  // cuts the stream if still open

  // Opens Drive and says hello; OK once the welcome arrived, else the
  // stream's final status (the server refused the car).
  // `instance_id` plays the car process's (empty: none said).
  grpc::Status Open(std::int32_t vertex, double battery = 0.8, std::int32_t robot_id = 0,
                    const std::string& instance_id = "");
  const v1::Welcome& welcome() const { return welcome_; }
  const std::string& session() const { return welcome_.session_id(); }
  std::int64_t epoch() const { return welcome_.epoch(); }
  const std::string& car_id() const { return car_id_; }

  // Sends a heartbeat every welcome().heartbeat_interval_ms from a thread
  // of its own, as a live car does, until Cut or Finish.
  void StartHeartbeats();

  bool Report(const v1::CarReport& report);
  bool Heartbeat();
  bool Arrived(std::int32_t vertex);
  bool Departed(std::int32_t vertex);

  // The first command (since the welcome) matching `want`, waiting up to `timeout`.
  std::optional<v1::ServerCommand> Await(const std::function<bool(const v1::ServerCommand&)>& want,
                                         std::chrono::milliseconds timeout = 10s);
  // True once the server ended the stream (within `timeout`).
  bool AwaitEnd(std::chrono::milliseconds timeout = 10s);

  void Cut();              // the car vanishes: cancel the stream
  grpc::Status Finish();   // half-close, wait for the server, final status

  // Fleet calls with this car's session (or an explicit one for misuse tests).
  grpc::Status ReservePath(const std::vector<std::int32_t>& path, bool wait,
                           v1::ReservePathReply* reply,
                           std::chrono::milliseconds deadline = 10s);
  grpc::Status ReserveTarget(std::int32_t target, bool wait, v1::ReservePathReply* reply,
                             std::chrono::milliseconds deadline = 10s);
  grpc::Status Reserve(v1::ReservePathRequest request, v1::ReservePathReply* reply,
                       std::chrono::milliseconds deadline);
  grpc::Status Release(std::int32_t vertex, std::string session = "", std::int64_t epoch = -1);
  grpc::Status Arrive(std::int32_t vertex, v1::ReportArrivalReply* reply = nullptr);

  // Pipelined grants (rules.h F3): waits for the Cleared command that hands
  // `vertex`, a claim of `grant`, to this car (or finds it already heard). Nullopt once cleared; else
  // the GrantCut that ended the grant before it, or, if none came within
  // `timeout` (or the stream ended), an empty GrantCut.
  std::optional<v1::GrantCut> AwaitCleared(const v1::Grant& grant, std::int32_t vertex,
                                           std::chrono::milliseconds timeout = 30s);

  // Drives a granted path the way a car must: arrive at each vertex, then
  // leave the one behind; a claimed vertex only once it was handed over.
  // Stops at the first refusal (returned), or ABORTED where the grant was cut.
  grpc::Status Drive(const v1::Grant& grant);

 private:
  void ReadLoop();
  void StopHeartbeats();

  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::Fleet::Stub> stub_;
  std::string car_id_;
  grpc::ClientContext context_;
  std::unique_ptr<grpc::ClientReaderWriter<v1::CarReport, v1::ServerCommand>> stream_;
  std::thread reader_;
  std::thread heartbeat_;
  bool stop_beats_ = false;  // guarded by mu_
  v1::Welcome welcome_;
  std::mutex write_mu_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<v1::ServerCommand> commands_;  // guarded by mu_
  // (grant, vertex) of every Cleared heard, whether or not Await took it.
  std::set<std::pair<std::int64_t, std::int32_t>> cleared_;  // guarded by mu_
  bool ended_ = false;                      // guarded by mu_
  bool finished_ = false;
  grpc::Status final_;
};

}  // namespace valet::testing

#endif  // VALET_TESTS_SERVER_RPC_CAR_CLIENT_H_
