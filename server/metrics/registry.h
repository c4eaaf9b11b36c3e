// Metrics a monitoring stack scrapes: counters, gauges and histograms kept
// in atomics, so code on the hot path (the ledger's writer thread, RPC
// handlers) only increments, and one Render() per scrape turns them into the
// Prometheus text format (version 0.0.4). No gRPC, no HTTP here.
//
// Metrics are registered once, at start-up, before any thread increments
// them; every series' labels are fixed then (so no series can be labelled
// by a car or vertex id and grow without bound). Scrape-time values (how
// many cars are connected, the database's size) come from collectors.
#ifndef VALET_SERVER_METRICS_REGISTRY_H_
#define VALET_SERVER_METRICS_REGISTRY_H_

#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

namespace valet::metrics {

// label name → value, in the order given.
using Labels = std::vector<std::pair<std::string, std::string>>;

class Counter {
 public:
  void Add(std::uint64_t n = 1) { value_.fetch_add(n, std::memory_order_relaxed); }
  std::uint64_t value() const { return value_.load(std::memory_order_relaxed); }

 private:
  std::atomic<std::uint64_t> value_{0};
};

class Gauge {
 public:
  void Set(std::int64_t v) { value_.store(v, std::memory_order_relaxed); }
  void Add(std::int64_t n) { value_.fetch_add(n, std::memory_order_relaxed); }
  std::int64_t value() const { return value_.load(std::memory_order_relaxed); }

 private:
  std::atomic<std::int64_t> value_{0};
};

// Fixed buckets, each an atomic count: Observe() takes no lock.
class Histogram {
 public:
  // `bounds` are the buckets' upper bounds, strictly increasing; +Inf is implied.
  explicit Histogram(std::vector<double> bounds);
  void Observe(double value);

  struct Snapshot {
    std::vector<double> bounds;
    std::vector<std::uint64_t> cumulative;  // per bound, then +Inf
    double sum = 0;
    std::uint64_t count = 0;
  };
  Snapshot Read() const;

 private:
  std::vector<double> bounds_;
  std::unique_ptr<std::atomic<std::uint64_t>[]> counts_;  // bounds_.size() + 1
  std::atomic<double> sum_{0};
};

// Latency buckets from 0.5 ms to 10 s.
std::vector<double> SecondsBuckets();

enum class Type { kCounter, kGauge, kHistogram };

// One value of a collected (scrape-time) gauge.
struct Sample {
  Labels labels;
  double value = 0;
};

class Registry {
 public:
  // REQUIRES: `name` is a valid metric name not registered before (with
  // other labels it may be: a family is one name with several label sets);
  // counters end in `_total`. Violations are programming errors (assert).
  // The references stay valid as long as the registry.
  Counter& AddCounter(const std::string& name, const std::string& help, Labels labels = {});
  Gauge& AddGauge(const std::string& name, const std::string& help, Labels labels = {});
  Histogram& AddHistogram(const std::string& name, const std::string& help,
                          std::vector<double> bounds, Labels labels = {});
  // A gauge family whose samples `collect` computes at each scrape.
  void AddCollectedGauge(const std::string& name, const std::string& help,
                         std::function<std::vector<Sample>()> collect);
  // The same for a counter family (a value that only grows, kept elsewhere:
  // the process's CPU time).
  void AddCollectedCounter(const std::string& name, const std::string& help,
                           std::function<std::vector<Sample>()> collect);

  // The exposition text: # HELP and # TYPE, then the family's samples,
  // families in registration order.
  std::string Render() const;

 private:
  struct Series {
    Labels labels;
    Counter* counter = nullptr;
    Gauge* gauge = nullptr;
    Histogram* histogram = nullptr;
  };
  struct Family {
    std::string name;
    std::string help;
    Type type;
    std::vector<Series> series;
    std::function<std::vector<Sample>()> collect;
  };
  Family& FamilyFor(const std::string& name, const std::string& help, Type type);

  mutable std::mutex mu_;  // guards families_ (registration vs. Render)
  std::vector<Family> families_;
  std::deque<Counter> counters_;
  std::deque<Gauge> gauges_;
  std::deque<Histogram> histograms_;
};

// Valid per the Prometheus data model: [a-zA-Z_:][a-zA-Z0-9_:]* for metric
// names, [a-zA-Z_][a-zA-Z0-9_]* for label names.
bool IsMetricName(const std::string& name);
bool IsLabelName(const std::string& name);

}  // namespace valet::metrics

#endif  // VALET_SERVER_METRICS_REGISTRY_H_
