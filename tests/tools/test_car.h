// A car for the valetctl tests, made of the Fleet calls a real car makes:
// a Drive stream (hello → welcome) whose commands a reader thread collects,
// and ReservePath / ReportArrival / ReleaseVertex with the car's session.
// The tests' lot has a long heartbeat timeout, so it needs no heartbeats.
#ifndef VALET_TESTS_TOOLS_TEST_CAR_H_
#define VALET_TESTS_TOOLS_TEST_CAR_H_

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "valet/v1/fleet.grpc.pb.h"

namespace valet::testing {

class TestCar {
 public:
  TestCar(const std::string& address, std::string car_id);
  ~TestCar();  // cancels the stream

  // hello at `vertex` → welcome. The stream's status when the server refuses.
  grpc::Status Open(std::int32_t vertex, double battery = 0.8);

  grpc::Status Reserve(const std::vector<std::int32_t>& path, v1::ReservePathReply* reply);
  grpc::Status Arrive(std::int32_t vertex);
  grpc::Status Release(std::int32_t vertex);

  // The first command since the welcome that `want` accepts (removed from
  // the queue), waiting up to `timeout`.
  std::optional<v1::ServerCommand> Await(const std::function<bool(const v1::ServerCommand&)>& want,
                                         std::chrono::milliseconds timeout = std::chrono::seconds(20));

 private:
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::Fleet::Stub> stub_;
  std::string car_id_;
  grpc::ClientContext context_;
  std::unique_ptr<grpc::ClientReaderWriter<v1::CarReport, v1::ServerCommand>> stream_;
  v1::Welcome welcome_;
  std::thread reader_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<v1::ServerCommand> commands_;  // guarded by mu_
  bool ended_ = false;                      // guarded by mu_
};

}  // namespace valet::testing

#endif  // VALET_TESTS_TOOLS_TEST_CAR_H_
