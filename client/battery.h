// Battery: a model of the car's charge. It drains in proportion to the
// distance driven and charges, at a charging vertex when told to, at a
// settable rate. It says when the level moved by a reporting step (so the
// server hears of changes without a report per tick), when the lot's
// "charged" threshold is reached, and when it is empty.
#ifndef VALET_CLIENT_BATTERY_H_
#define VALET_CLIENT_BATTERY_H_

#include <optional>

#include "common/status.h"

namespace valet::car {

struct BatteryConfig {
  double level = 1;                 // fraction 0..1 at start
  double drain_per_unit = 0.0005;   // fraction per sim unit driven (2000 units on a full charge)
  double charge_per_s = 0.02;       // fraction per second while charging
  double report_step = 0.01;        // report when the level moved this much since the last report
  double charged_threshold = 0.9;   // lot policy: charging stops here
};

struct BatteryTick {
  std::optional<double> report;  // the level to report now
  bool charged = false;          // charging just reached the threshold (and stopped)
  bool emptied = false;          // the level just reached zero
};

class Battery {
 public:
  // INVALID_ARGUMENT naming the setting that is out of range.
  static Result<Battery> Create(BatteryConfig config);

  // Charging starts (at a charging vertex); stops by itself at the threshold.
  void StartCharging() { charging_ = level_ < config_.charged_threshold; }
  void StopCharging() { charging_ = false; }
  void set_charged_threshold(double fraction) { config_.charged_threshold = fraction; }

  // `distance` driven and `elapsed_s` passed since the last step.
  BatteryTick Step(double distance, double elapsed_s);

  double level() const { return level_; }
  bool charging() const { return charging_; }
  bool empty() const { return level_ <= 0; }

 private:
  explicit Battery(BatteryConfig config) : config_(config), level_(config.level),
                                           reported_(config.level) {}
  BatteryConfig config_;
  double level_;
  double reported_;  // the last level reported
  bool charging_ = false;
};

}  // namespace valet::car

#endif  // VALET_CLIENT_BATTERY_H_
