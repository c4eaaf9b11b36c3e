// A call that does no ledger work, made beside the swarm: one
// grpc.health.v1 Check every `every` on a channel of its own, timed from
// send to reply. Under the swarm's load it is the floor any Fleet call
// stands on (loopback, both gRPC stacks, the scheduler); a grant's latency
// above it is what the ledger adds.
#ifndef VALET_BENCH_SWARM_HEALTH_PROBE_H_
#define VALET_BENCH_SWARM_HEALTH_PROBE_H_

#include <atomic>
#include <chrono>
#include <string>
#include <thread>

#include "bench/support/latency.h"

namespace valet::bench {

class HealthProbe {
 public:
  HealthProbe(std::string address, std::chrono::milliseconds every);
  ~HealthProbe();  // stops, if Stop was not called
  HealthProbe(const HealthProbe&) = delete;
  HealthProbe& operator=(const HealthProbe&) = delete;

  // Ends the calls; the samples of those that answered SERVING.
  LatencySamples Stop();
  long failures() const { return failures_.load(); }  // any other answer, or none

 private:
  void Loop();

  const std::string address_;
  const std::chrono::milliseconds every_;
  std::atomic<bool> stop_{false};
  std::atomic<long> failures_{0};
  LatencySamples samples_;  // written by thread_ only, until it is joined
  std::thread thread_;
};

}  // namespace valet::bench

#endif  // VALET_BENCH_SWARM_HEALTH_PROBE_H_
