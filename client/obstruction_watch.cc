#include "client/obstruction_watch.h"

#include <algorithm>
#include <cstdio>

namespace valet::car {
namespace {

using std::chrono::duration_cast;
using std::chrono::milliseconds;

}  // namespace

std::string_view LevelName(Level level) {
  switch (level) {
    case Level::kWarning: return "warning";
    case Level::kUrgent: return "urgent";
    case Level::kCritical: return "critical";
  }
  return "?";
}

std::string ObstructionReport::Describe() const {
  char text[160];
  if (cleared) {
    std::snprintf(text, sizeof text, "obstruction cleared after %.1f s (worst level %s)",
                  static_cast<double>(duration.count()) / 1000, LevelName(level).data());
  } else {
    std::snprintf(text, sizeof text, "obstruction ahead: IR %.2f, stopped for %.1f s",
                  min_reading, static_cast<double>(duration.count()) / 1000);
  }
  return text;
}

Result<ObstructionWatch> ObstructionWatch::Create(ObstructionConfig c) {
  if (!(c.ir_threshold > 0 && c.ir_threshold <= dss::kIrRange)) {
    return Status::InvalidArgument("obstruction watch: ir_threshold must be in (0, 12], got " +
                                   std::to_string(c.ir_threshold));
  }
  if (!(c.clear_margin >= 0)) {
    return Status::InvalidArgument("obstruction watch: clear_margin must be >= 0, got " +
                                   std::to_string(c.clear_margin));
  }
  if (c.clear_hold.count() < 0 || c.urgent_after.count() < 0) {
    return Status::InvalidArgument("obstruction watch: clear_hold and urgent_after must be >= 0");
  }
  if (c.urgent_after >= c.critical_after) {
    // A lot with a short timeout: urgent comes halfway to critical.
    c.urgent_after = c.critical_after / 2;
  }
  return ObstructionWatch(c);
}

ObstructionTick ObstructionWatch::Step(const dss::IrReadings& ir, SteadyTime now) {
  const double closest = *std::min_element(ir.begin(), ir.end());
  ObstructionTick tick;
  if (!since_) {
    if (closest < config_.ir_threshold) {
      since_ = now;
      clear_since_.reset();
      level_ = Level::kWarning;
      min_reading_ = closest;
      tick.report = ObstructionReport{false, level_, milliseconds(0), closest};
    }
    tick.obstructed = since_.has_value();
    return tick;
  }
  const milliseconds lasted = duration_cast<milliseconds>(now - *since_);
  min_reading_ = closest;
  if (closest >= config_.ir_threshold + config_.clear_margin) {
    if (!clear_since_) clear_since_ = now;
    if (now - *clear_since_ >= config_.clear_hold) {
      tick.report = ObstructionReport{true, level_, lasted, closest};
      since_.reset();
      clear_since_.reset();
      return tick;  // not obstructed: the wheels may turn on this tick
    }
  } else {
    clear_since_.reset();
  }
  Level due = Level::kWarning;
  if (lasted >= config_.urgent_after) due = Level::kUrgent;
  if (lasted >= config_.critical_after) due = Level::kCritical;
  if (due > level_) {
    level_ = due;
    tick.report = ObstructionReport{false, level_, lasted, closest};
  }
  tick.obstructed = true;
  return tick;
}

std::optional<ObstructionReport> ObstructionWatch::Reset(SteadyTime now) {
  if (!since_) return std::nullopt;
  ObstructionReport cleared{true, level_, duration_cast<milliseconds>(now - *since_), min_reading_};
  since_.reset();
  clear_since_.reset();
  return cleared;
}

std::optional<ObstructionReport> ObstructionWatch::Current(SteadyTime now) const {
  if (!since_) return std::nullopt;
  return ObstructionReport{false, level_, duration_cast<milliseconds>(now - *since_),
                           min_reading_};
}

}  // namespace valet::car
