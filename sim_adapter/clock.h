// The time source DssLink stamps poses with, injectable so that staleness can
// be tested without waiting.
#ifndef VALET_SIM_ADAPTER_CLOCK_H_
#define VALET_SIM_ADAPTER_CLOCK_H_

#include <chrono>

namespace valet {

class Clock {
 public:
  using time_point = std::chrono::steady_clock::time_point;
  virtual ~Clock() = default;
  // REQUIRES: safe to call from any thread; never goes backwards.
  virtual time_point Now() const = 0;
};

class SteadyClock final : public Clock {
 public:
  time_point Now() const override { return std::chrono::steady_clock::now(); }
};

}  // namespace valet

#endif  // VALET_SIM_ADAPTER_CLOCK_H_
