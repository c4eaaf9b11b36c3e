// ObstructionWatch: decides from the four front IR readings, on the tick
// they arrive, whether the wheels must stop — no server round trip — and
// what to report about it.
//
// - Any reading below the lot's threshold: obstructed at once (wheels zero),
//   reported as WARNING.
// - Still obstructed after `urgent_after`: reported again as URGENT; at the
//   lot's obstruction timeout: again as CRITICAL (the server then starts the
//   ordered shutdown).
// - Clear only when every reading has been at or above threshold +
//   `clear_margin` for `clear_hold` (hysteresis: a reading hovering at the
//   threshold does not make the car lurch), reported with the duration and
//   the highest level reached.
#ifndef VALET_CLIENT_OBSTRUCTION_WATCH_H_
#define VALET_CLIENT_OBSTRUCTION_WATCH_H_

#include <chrono>
#include <optional>
#include <string>

#include "common/status.h"
#include "sim_adapter/protocol.h"

namespace valet::car {

using SteadyTime = std::chrono::steady_clock::time_point;

enum class Level { kWarning = 1, kUrgent = 2, kCritical = 3 };  // as valet.v1.ExceptionLevel
std::string_view LevelName(Level level);

struct ObstructionConfig {
  double ir_threshold = 4;                               // lot policy
  std::chrono::milliseconds critical_after{10'000};      // lot policy: obstruction timeout
  std::chrono::milliseconds urgent_after{3'000};
  double clear_margin = 1.0;                             // IR units above the threshold
  std::chrono::milliseconds clear_hold{300};
};

struct ObstructionReport {
  bool cleared = false;
  Level level = Level::kWarning;
  std::chrono::milliseconds duration{0};  // since the obstruction began
  double min_reading = 0;                 // the closest IR reading of this tick
  std::string Describe() const;           // for the operator, < 200 characters
};

struct ObstructionTick {
  bool obstructed = false;                  // wheels must be zero now
  std::optional<ObstructionReport> report;  // a start, a level change or the clearance
};

class ObstructionWatch {
 public:
  // INVALID_ARGUMENT naming the setting: threshold outside (0, 12],
  // negative margin or durations, urgent_after not before critical_after.
  static Result<ObstructionWatch> Create(ObstructionConfig config);

  ObstructionTick Step(const dss::IrReadings& ir, SteadyTime now);
  bool obstructed() const { return since_.has_value(); }
  Level level() const { return level_; }
  // The car no longer drives (its grant ended or was cut): an obstruction in
  // its way no longer matters. Returns the clearance to report, if any.
  std::optional<ObstructionReport> Reset(SteadyTime now);
  // The report that says the obstruction goes on (after a reconnect), if it does.
  std::optional<ObstructionReport> Current(SteadyTime now) const;

 private:
  explicit ObstructionWatch(ObstructionConfig config) : config_(config) {}
  ObstructionConfig config_;
  std::optional<SteadyTime> since_;       // set while obstructed
  std::optional<SteadyTime> clear_since_; // readings clear since then
  Level level_ = Level::kWarning;
  double min_reading_ = dss::kIrRange;
};

}  // namespace valet::car

#endif  // VALET_CLIENT_OBSTRUCTION_WATCH_H_
