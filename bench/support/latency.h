// Latency samples of one benchmark cell and their order statistics. Every
// figure a table prints comes from here: nothing is estimated.
#ifndef VALET_BENCH_SUPPORT_LATENCY_H_
#define VALET_BENCH_SUPPORT_LATENCY_H_

#include <chrono>
#include <cstdint>
#include <vector>

namespace valet::bench {

using Clock = std::chrono::steady_clock;

struct LatencySummary {
  std::size_t count = 0;
  double p50_ms = 0;
  double p99_ms = 0;
  double max_ms = 0;
  double mean_ms = 0;
};

class LatencySamples {
 public:
  void Add(Clock::duration d) { ns_.push_back(std::chrono::duration_cast<std::chrono::nanoseconds>(d).count()); }
  void Merge(const LatencySamples& other) { ns_.insert(ns_.end(), other.ns_.begin(), other.ns_.end()); }
  std::size_t size() const { return ns_.size(); }
  // Nearest-rank percentiles; all zero when there are no samples.
  LatencySummary Summarize() const;

 private:
  std::vector<std::int64_t> ns_;
};

double Seconds(Clock::duration d);

}  // namespace valet::bench

#endif  // VALET_BENCH_SUPPORT_LATENCY_H_
