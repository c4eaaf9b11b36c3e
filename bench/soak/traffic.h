// Continuous traffic for the live benchmarks: a thread that keeps every idle
// car on a mission. Each round it reads Admin.ListCars and ListVertices; a
// car standing idle at the target it was sent to has completed a mission; an
// idle car is sent (Admin.SendCar) to a parking spot chosen at random among
// those nobody holds and no other car is heading for. So reservations and
// releases never stop, and the ledger's queue sees waiting requests whenever
// two paths share a lane.
#ifndef VALET_BENCH_SOAK_TRAFFIC_H_
#define VALET_BENCH_SOAK_TRAFFIC_H_

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "valet/v1/admin.grpc.pb.h"

namespace valet::bench {

struct TrafficCounts {
  int64_t sent = 0;            // SendCar accepted
  int64_t sent_waiting = 0;    // ... of which queued (the path was not free at once)
  int64_t completed = 0;       // a car reached the target it was sent to
  int64_t refused = 0;         // SendCar answered with an error (retried next round)
  int64_t rounds = 0;
  int64_t admin_errors = 0;    // ListCars / ListVertices failed
  std::map<std::string, int64_t> refusals;  // "CODE: message" → count
};

class Traffic {
 public:
  // Starts the thread: a round every `period` (wall clock).
  Traffic(v1::Admin::Stub* admin, std::vector<int> targets, uint32_t seed,
          std::chrono::milliseconds period);
  ~Traffic();  // stops it
  void Stop();
  TrafficCounts counts() const;
  // Cars by state name (CAR_IDLE, CAR_DRIVING, ...) in the last round.
  std::map<std::string, int> states() const;

 private:
  void Run();
  void Round();

  v1::Admin::Stub* admin_;
  const std::vector<int> targets_;
  std::mt19937 rng_;
  const std::chrono::milliseconds period_;
  std::map<std::string, int> sent_to_;  // car → target of its mission in flight
  mutable std::mutex mu_;
  TrafficCounts counts_;
  std::map<std::string, int> states_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace valet::bench

#endif  // VALET_BENCH_SOAK_TRAFFIC_H_
