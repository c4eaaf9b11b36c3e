// A benchmark car over gRPC: a Fleet.Drive stream (hello → welcome, then a
// heartbeat so the server does not mark it lost) and the unary calls a car
// makes with its session — ReservePath and ReleaseVertex.
#ifndef VALET_BENCH_LEDGER_GRPC_CAR_H_
#define VALET_BENCH_LEDGER_GRPC_CAR_H_

#include <grpcpp/grpcpp.h>

#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "valet/v1/fleet.grpc.pb.h"

namespace valet::bench {

class GrpcCar {
 public:
  // Each car has its own channel (its own connection), as a car process would.
  GrpcCar(const std::string& address, std::string car_id);
  ~GrpcCar();
  GrpcCar(const GrpcCar&) = delete;
  GrpcCar& operator=(const GrpcCar&) = delete;

  // Says hello standing on `vertex`; OK once welcomed.
  grpc::Status Open(std::int32_t vertex);
  grpc::Status ReservePath(const std::vector<std::int32_t>& path, bool wait, v1::Grant* grant);
  grpc::Status ReleaseVertex(std::int32_t vertex);

 private:
  void Close();

  std::string car_id_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::Fleet::Stub> stub_;
  grpc::ClientContext drive_;
  std::unique_ptr<grpc::ClientReaderWriter<v1::CarReport, v1::ServerCommand>> stream_;
  v1::Welcome welcome_;
  std::thread reader_;     // drains server commands
  std::thread heartbeat_;  // keeps the session alive
  std::mutex mu_;
  std::condition_variable cv_;
  bool closing_ = false;  // guarded by mu_
};

}  // namespace valet::bench

#endif  // VALET_BENCH_LEDGER_GRPC_CAR_H_
