// Many synthetic cars against a real valet-server, all on gRPC's callback
// API so a thousand cars cost their process a handful of threads (a
// tests/ CarClient costs two each). Each car is one Fleet.Drive stream:
// hello on its own vertex, then a pose every `pose_every`.
//
// Standing still they are load (drain_swarm_test). Given `legs`, they drive
// without a simulator once StartDriving() is called: ReservePath(wait) for
// the next leg, then poses interpolated along the granted path, an arrival
// at each vertex and a release of the vertex left (the unary ReportArrival
// and ReleaseVertex, Drive's `arrived`/`departed` with a reply, so the next
// ReservePath never overtakes them), and the next leg. With pipelining a car
// waits at a claimed vertex until its `cleared` arrives (rules.h F1-F3).
//
// Half the cars (every odd one, with `close_on_shutdown`) half-close their
// stream when told `shutdown`, as a real car does; the others keep it open,
// so a drain must cut them.
#ifndef VALET_SUPPORT_SWARM_H_
#define VALET_SUPPORT_SWARM_H_

#include <grpcpp/grpcpp.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "valet/v1/fleet.grpc.pb.h"

namespace valet::support {

class DriveSwarm {
 public:
  // A leg: an explicit path (its first vertex is where the car stands) or,
  // with one vertex, the target form of ReservePath.
  using Leg = std::vector<std::int32_t>;

  struct Options {
    // Every member has a default, so `{address, cars}` names only what it
    // needs (GCC's -Wmissing-field-initializers).
    std::string address{};
    int cars = 1000;
    std::string prefix = "swarm-";
    std::int32_t first_vertex = 1;       // car i says hello on first_vertex + i ...
    std::vector<std::int32_t> vertices{};  // ... unless given here (one per car)
    double battery = 0.9;
    std::chrono::milliseconds pose_every{100};
    // Each car's clock is its own, as with real car processes: the cars
    // tick in 10 groups spread over `pose_every`. In step: all on one tick,
    // so every 100 ms a thousand cars' calls arrive at once (the worst case).
    bool in_step = false;
    bool close_on_shutdown = true;  // the odd cars half-close on `shutdown`
    // Driving: car i drives legs[i] in a loop after StartDriving(). Empty: never.
    std::vector<std::vector<Leg>> legs{};
    std::chrono::milliseconds edge_time{1000};          // to drive one edge
    std::chrono::milliseconds reserve_deadline{10000};  // of each ReservePath
  };

  // Counters the cars update; read with Await or directly.
  struct Counts {
    std::atomic<int> welcomed{0};
    std::atomic<int> told_shutdown{0};
    std::atomic<int> ended{0};           // the stream's final status arrived
    std::atomic<int> reserves_ended{0};  // ReservePath calls answered (any status)
    std::atomic<int> granted{0};
    std::atomic<long> poses{0};          // written, not merely queued
    std::atomic<long> arrivals{0};       // ReportArrival answered OK
    std::atomic<long> departures{0};     // ReleaseVertex answered OK
    std::atomic<long> errors{0};         // a non-OK status or a command no car expects
    std::mutex mu;
    std::condition_variable cv;
    std::vector<std::int64_t> grant_ns;        // guarded by mu: send → OK reply
    std::map<int, int> reserve_codes;          // guarded by mu: status code → calls
    std::vector<std::string> error_samples;    // guarded by mu: the first few errors
    void Bump(std::atomic<int>& counter);
    void Error(const std::string& what);
  };

  explicit DriveSwarm(Options options);
  // Stops the cars, cancels what is still open and waits for every call and
  // stream to end.
  ~DriveSwarm();
  DriveSwarm(const DriveSwarm&) = delete;
  DriveSwarm& operator=(const DriveSwarm&) = delete;

  // Opens every stream (the hellos go out at once) and starts the poses.
  // With legs, first reads the vertex positions (Fleet.GetMap); false, with
  // why(), when that fails.
  bool Start();
  // The cars begin their legs at their next pose tick.
  void StartDriving();
  // One ReservePath(path, wait=true) for `car`, outside any leg: its answer
  // is only counted (reserves_ended, granted, reserve_codes). A car not
  // welcomed yet, or with a call in flight, is refused (false).
  bool Reserve(int car, const Leg& path);

  // True once `counter` reached `n` within `timeout`.
  bool Await(const std::atomic<int>& counter, int n, std::chrono::milliseconds timeout);
  Counts& counts() { return counts_; }
  int cars() const { return options_.cars; }
  const std::string& why() const { return why_; }
  // Drive reports sent so far: poses, arrivals and departures.
  long reports() const;

 private:
  class Car;
  friend class Car;
  void PoseLoop();
  // Calls in flight, so the destructor waits for their callbacks.
  void CallStarted();
  void CallEnded();

  Options options_;
  std::vector<std::unique_ptr<v1::Fleet::Stub>> stubs_;  // one channel per 100 cars
  std::unordered_map<std::int32_t, std::pair<double, double>> positions_;  // from GetMap
  Counts counts_;
  std::vector<std::unique_ptr<Car>> cars_;
  std::string why_;
  std::atomic<bool> driving_{false};
  std::mutex mu_;
  std::condition_variable cv_;
  bool stopping_ = false;  // guarded by mu_
  int in_flight_ = 0;      // guarded by mu_
  std::thread poser_;
};

}  // namespace valet::support

#endif  // VALET_SUPPORT_SWARM_H_
