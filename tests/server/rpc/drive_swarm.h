// Many synthetic cars, each one Fleet.Drive stream: hello on its own vertex,
// then a pose every `pose_every`, all on gRPC's callback API so a thousand
// streams cost the test a handful of threads (a CarClient costs two each).
// They never drive; they are load. Half of them (every odd one, with
// `close_on_shutdown`) half-close their stream when told `shutdown`, as a
// real car does; the others keep it open, so a drain must cut them.
#ifndef VALET_TESTS_SERVER_RPC_DRIVE_SWARM_H_
#define VALET_TESTS_SERVER_RPC_DRIVE_SWARM_H_

#include <grpcpp/grpcpp.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "valet/v1/fleet.grpc.pb.h"

namespace valet::testing {

class DriveSwarm {
 public:
  struct Options {
    std::string address;
    int cars = 1000;
    std::string prefix = "swarm-";
    std::int32_t first_vertex = 1;  // car i says hello on first_vertex + i
    double battery = 0.9;
    std::chrono::milliseconds pose_every{100};
    bool close_on_shutdown = true;  // the odd cars half-close on `shutdown`
  };

  // Counters the cars update; read with Await or directly.
  struct Counts {
    std::atomic<int> welcomed{0};
    std::atomic<int> told_shutdown{0};
    std::atomic<int> ended{0};  // the stream's final status arrived
    std::atomic<long> poses{0};
    std::mutex mu;
    std::condition_variable cv;
    void Bump(std::atomic<int>& counter);
  };

  explicit DriveSwarm(Options options);
  ~DriveSwarm();  // cancels what is still open and waits for every stream to end
  DriveSwarm(const DriveSwarm&) = delete;
  DriveSwarm& operator=(const DriveSwarm&) = delete;

  // Opens every stream (the hellos go out at once) and starts the poses.
  void Start();
  // True once `counter` reached `n` within `timeout`.
  bool Await(const std::atomic<int>& counter, int n, std::chrono::milliseconds timeout);
  Counts& counts() { return counts_; }
  int cars() const { return options_.cars; }

 private:
  class Car;
  void PoseLoop();

  Options options_;
  std::vector<std::unique_ptr<v1::Fleet::Stub>> stubs_;  // one channel per 100 cars
  Counts counts_;
  std::vector<std::unique_ptr<Car>> cars_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool stopping_ = false;  // guarded by mu_
  std::thread poser_;
};

}  // namespace valet::testing

#endif  // VALET_TESTS_SERVER_RPC_DRIVE_SWARM_H_
