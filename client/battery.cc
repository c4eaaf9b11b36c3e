#include "client/battery.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace valet::car {
namespace {

bool Fraction(double v) { return std::isfinite(v) && v >= 0 && v <= 1; }

Status OutOfRange(const char* name, double v, const char* range) {
  return Status::InvalidArgument(std::string("battery: ") + name + " must be " + range + ", got " +
                                 std::to_string(v));
}

}  // namespace

Result<Battery> Battery::Create(BatteryConfig c) {
  if (!Fraction(c.level)) return OutOfRange("level", c.level, "in 0..1");
  if (!Fraction(c.charged_threshold)) {
    return OutOfRange("charged_threshold", c.charged_threshold, "in 0..1");
  }
  if (!(std::isfinite(c.drain_per_unit) && c.drain_per_unit >= 0)) {
    return OutOfRange("drain_per_unit", c.drain_per_unit, ">= 0");
  }
  if (!(std::isfinite(c.charge_per_s) && c.charge_per_s > 0)) {
    return OutOfRange("charge_per_s", c.charge_per_s, "> 0");
  }
  if (!(c.report_step > 0 && c.report_step <= 1)) {
    return OutOfRange("report_step", c.report_step, "in (0, 1]");
  }
  return Battery(c);
}

BatteryTick Battery::Step(double distance, double elapsed_s) {
  BatteryTick tick;
  const bool had_charge = level_ > 0;
  level_ = std::max(0.0, level_ - config_.drain_per_unit * std::max(0.0, distance));
  if (charging_) {
    level_ = std::min(config_.charged_threshold,
                      level_ + config_.charge_per_s * std::max(0.0, elapsed_s));
    if (level_ >= config_.charged_threshold) {
      charging_ = false;
      tick.charged = true;
    }
  }
  tick.emptied = had_charge && level_ <= 0;
  if (std::abs(level_ - reported_) >= config_.report_step || tick.charged || tick.emptied) {
    reported_ = level_;
    tick.report = level_;
  }
  return tick;
}

}  // namespace valet::car
