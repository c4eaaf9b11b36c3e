#include "server/metrics/registry.h"

#include <cassert>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace valet::metrics {
namespace {

bool NameChar(char c, bool first, bool colon) {
  const bool alpha = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_' ||
                     (colon && c == ':');
  return alpha || (!first && c >= '0' && c <= '9');
}

bool IsName(const std::string& s, bool colon) {
  if (s.empty()) return false;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (!NameChar(s[i], i == 0, colon)) return false;
  }
  return true;
}

std::string FormatValue(double v) {
  if (std::isinf(v)) return v > 0 ? "+Inf" : "-Inf";
  if (std::isnan(v)) return "NaN";
  if (v == std::floor(v) && std::fabs(v) < 1e15) {
    return std::to_string(static_cast<std::int64_t>(v));
  }
  // The shortest text that reads back as the same double ("0.0005", not
  // "0.00050000000000000001").
  char buf[32];
  for (int precision = 6; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

// Label values escape backslash, double quote and newline; HELP text
// backslash and newline (the text format's rules).
std::string Escape(const std::string& s, bool quote) {
  std::string out;
  for (char c : s) {
    if (c == '\\') {
      out += "\\\\";
    } else if (c == '\n') {
      out += "\\n";
    } else if (quote && c == '"') {
      out += "\\\"";
    } else {
      out += c;
    }
  }
  return out;
}

std::string LabelText(const Labels& labels, const std::string& extra_name = "",
                      const std::string& extra_value = "") {
  if (labels.empty() && extra_name.empty()) return "";
  std::string out = "{";
  bool first = true;
  for (const auto& [k, v] : labels) {
    out += (first ? "" : ",") + k + "=\"" + Escape(v, true) + "\"";
    first = false;
  }
  if (!extra_name.empty()) {
    out += (first ? "" : ",") + extra_name + "=\"" + extra_value + "\"";
  }
  return out + "}";
}

const char* TypeName(Type t) {
  switch (t) {
    case Type::kCounter: return "counter";
    case Type::kGauge: return "gauge";
    case Type::kHistogram: return "histogram";
  }
  return "untyped";
}

}  // namespace

bool IsMetricName(const std::string& name) { return IsName(name, true); }
bool IsLabelName(const std::string& name) { return IsName(name, false); }

Histogram::Histogram(std::vector<double> bounds)
    : bounds_(std::move(bounds)),
      counts_(std::make_unique<std::atomic<std::uint64_t>[]>(bounds_.size() + 1)) {
  for (std::size_t i = 1; i < bounds_.size(); ++i) assert(bounds_[i - 1] < bounds_[i]);
}

void Histogram::Observe(double value) {
  std::size_t i = 0;
  while (i < bounds_.size() && value > bounds_[i]) ++i;
  counts_[i].fetch_add(1, std::memory_order_relaxed);
  sum_.fetch_add(value, std::memory_order_relaxed);
}

Histogram::Snapshot Histogram::Read() const {
  Snapshot s;
  s.bounds = bounds_;
  std::uint64_t running = 0;
  for (std::size_t i = 0; i <= bounds_.size(); ++i) {
    running += counts_[i].load(std::memory_order_relaxed);
    s.cumulative.push_back(running);
  }
  // The count is the +Inf bucket, so _count and the buckets always agree
  // even while observations land during the read.
  s.count = running;
  s.sum = sum_.load(std::memory_order_relaxed);
  return s;
}

std::vector<double> SecondsBuckets() {
  return {0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10};
}

Registry::Family& Registry::FamilyFor(const std::string& name, const std::string& help,
                                      Type type) {
  assert(IsMetricName(name));
  assert(type != Type::kCounter || (name.size() > 6 && name.substr(name.size() - 6) == "_total"));
  for (Family& f : families_) {
    if (f.name == name) {
      assert(f.type == type && !f.collect);
      return f;
    }
  }
  families_.push_back(Family{name, help, type, {}, nullptr});
  return families_.back();
}

Counter& Registry::AddCounter(const std::string& name, const std::string& help, Labels labels) {
  std::lock_guard lock(mu_);
  Family& f = FamilyFor(name, help, Type::kCounter);
  Counter& c = counters_.emplace_back();
  f.series.push_back(Series{std::move(labels), &c, nullptr, nullptr});
  return c;
}

Gauge& Registry::AddGauge(const std::string& name, const std::string& help, Labels labels) {
  std::lock_guard lock(mu_);
  Family& f = FamilyFor(name, help, Type::kGauge);
  Gauge& g = gauges_.emplace_back();
  f.series.push_back(Series{std::move(labels), nullptr, &g, nullptr});
  return g;
}

Histogram& Registry::AddHistogram(const std::string& name, const std::string& help,
                                  std::vector<double> bounds, Labels labels) {
  std::lock_guard lock(mu_);
  Family& f = FamilyFor(name, help, Type::kHistogram);
  Histogram& h = histograms_.emplace_back(std::move(bounds));
  f.series.push_back(Series{std::move(labels), nullptr, nullptr, &h});
  return h;
}

void Registry::AddCollectedGauge(const std::string& name, const std::string& help,
                                 std::function<std::vector<Sample>()> collect) {
  std::lock_guard lock(mu_);
  assert(IsMetricName(name));
  families_.push_back(Family{name, help, Type::kGauge, {}, std::move(collect)});
}

void Registry::AddCollectedCounter(const std::string& name, const std::string& help,
                                   std::function<std::vector<Sample>()> collect) {
  std::lock_guard lock(mu_);
  assert(IsMetricName(name) && name.size() > 6 && name.substr(name.size() - 6) == "_total");
  families_.push_back(Family{name, help, Type::kCounter, {}, std::move(collect)});
}

std::string Registry::Render() const {
  std::lock_guard lock(mu_);
  std::string out;
  for (const Family& f : families_) {
    out += "# HELP " + f.name + " " + Escape(f.help, false) + "\n";
    out += "# TYPE " + f.name + " " + TypeName(f.type) + "\n";
    if (f.collect) {
      for (const Sample& s : f.collect()) {
        out += f.name + LabelText(s.labels) + " " + FormatValue(s.value) + "\n";
      }
      continue;
    }
    for (const Series& s : f.series) {
      if (s.counter != nullptr) {
        out += f.name + LabelText(s.labels) + " " + std::to_string(s.counter->value()) + "\n";
      } else if (s.gauge != nullptr) {
        out += f.name + LabelText(s.labels) + " " + std::to_string(s.gauge->value()) + "\n";
      } else {
        const Histogram::Snapshot h = s.histogram->Read();
        for (std::size_t i = 0; i < h.cumulative.size(); ++i) {
          const std::string le = i < h.bounds.size() ? FormatValue(h.bounds[i]) : "+Inf";
          out += f.name + "_bucket" + LabelText(s.labels, "le", le) + " " +
                 std::to_string(h.cumulative[i]) + "\n";
        }
        out += f.name + "_sum" + LabelText(s.labels) + " " + FormatValue(h.sum) + "\n";
        out += f.name + "_count" + LabelText(s.labels) + " " + std::to_string(h.count) + "\n";
      }
    }
  }
  return out;
}

}  // namespace valet::metrics
