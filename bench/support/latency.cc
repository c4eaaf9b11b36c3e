#include "bench/support/latency.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace valet::bench {

LatencySummary LatencySamples::Summarize() const {
  LatencySummary out;
  out.count = ns_.size();
  if (ns_.empty()) return out;
  std::vector<std::int64_t> sorted = ns_;
  std::sort(sorted.begin(), sorted.end());
  const auto rank = [&](double q) {
    const auto i = static_cast<std::size_t>(std::ceil(q * static_cast<double>(sorted.size())));
    return static_cast<double>(sorted[std::clamp<std::size_t>(i, 1, sorted.size()) - 1]) / 1e6;
  };
  out.p50_ms = rank(0.50);
  out.p99_ms = rank(0.99);
  out.max_ms = static_cast<double>(sorted.back()) / 1e6;
  out.mean_ms = static_cast<double>(std::accumulate(sorted.begin(), sorted.end(), std::int64_t{0})) /
                static_cast<double>(sorted.size()) / 1e6;
  return out;
}

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

}  // namespace valet::bench
