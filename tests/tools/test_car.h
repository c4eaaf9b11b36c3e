// A car for the valetctl tests: the RPC tests' CarClient (a Drive stream
// whose commands a reader thread collects, plus the car's unary Fleet calls),
// addressed by "host:port" and with the few calls these tests make. The
// tests' lot has a long heartbeat timeout, so it needs no heartbeats.
#ifndef VALET_TESTS_TOOLS_TEST_CAR_H_
#define VALET_TESTS_TOOLS_TEST_CAR_H_

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "tests/server/rpc/car_client.h"

namespace valet::testing {

class TestCar {
 public:
  TestCar(const std::string& address, std::string car_id)
      : car_(grpc::CreateChannel(address, grpc::InsecureChannelCredentials()),
             std::move(car_id)) {}

  // hello at `vertex` → welcome. The stream's status when the server refuses.
  grpc::Status Open(std::int32_t vertex, double battery = 0.8) {
    return car_.Open(vertex, battery);
  }
  // Fail-fast reservation of an explicit path.
  grpc::Status Reserve(const std::vector<std::int32_t>& path, v1::ReservePathReply* reply) {
    return car_.ReservePath(path, /*wait=*/false, reply, std::chrono::seconds(20));
  }
  grpc::Status Arrive(std::int32_t vertex) { return car_.Arrive(vertex); }
  grpc::Status Release(std::int32_t vertex) { return car_.Release(vertex); }
  // One report on the Drive stream (a pose, an exception, ...).
  bool Report(const v1::CarReport& report) { return car_.Report(report); }

  // The first command since the welcome that `want` accepts (removed from
  // the queue), waiting up to `timeout`.
  std::optional<v1::ServerCommand> Await(const std::function<bool(const v1::ServerCommand&)>& want,
                                         std::chrono::milliseconds timeout = std::chrono::seconds(20)) {
    return car_.Await(want, timeout);
  }

 private:
  CarClient car_;
};

}  // namespace valet::testing

#endif  // VALET_TESTS_TOOLS_TEST_CAR_H_
