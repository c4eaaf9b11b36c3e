#include "server/manager/manager_loop.h"

#include <algorithm>
#include <chrono>

namespace valet {

namespace {
// Upper bound on a sleep, so a clock that is not steady_clock cannot leave
// a timed check waiting long.
constexpr std::int64_t kMaxSleepMs = 200;
}  // namespace

ManagerLoop::ManagerLoop(std::unique_ptr<ParkingManager> manager, ManagerClock clock)
    : manager_(std::move(manager)), clock_(std::move(clock)), thread_([this] { Run(); }) {}

ManagerLoop::~ManagerLoop() {
  {
    MutexLock lock(mu_);
    stopping_ = true;
  }
  cv_.NotifyOne();
  thread_.join();
}

void ManagerLoop::Post(std::function<void(ParkingManager&)> event) {
  {
    MutexLock lock(mu_);
    queue_.push_back(std::move(event));
  }
  cv_.NotifyOne();
}

void ManagerLoop::BeginDrain() {
  {
    MutexLock lock(mu_);
    drain_requested_ = true;  // set under mu_: the loop checks it before it sleeps
  }
  cv_.NotifyOne();
}

bool ManagerLoop::TakeDrainRequest() { return drain_requested_.exchange(false); }

void ManagerLoop::Run() {
  while (true) {
    if (TakeDrainRequest()) manager_->BeginDrain();
    // Timed checks first, so a steady stream of reports cannot starve them.
    const std::optional<std::int64_t> due = manager_->NextDeadline();
    if (due && clock_() >= *due) {
      manager_->Tick();
      continue;
    }
    // Then everything queued so far, as one batch: NextDeadline walks every
    // car, and checked after each event it took a twentieth of the server's
    // CPU with a thousand cars (issue 15).
    std::deque<std::function<void(ParkingManager&)>> batch;
    {
      MutexLock lock(mu_);
      if (queue_.empty()) {
        if (drain_requested_) continue;
        if (stopping_) return;
        const std::int64_t sleep_ms =
            due ? std::clamp<std::int64_t>(*due - clock_(), 1, kMaxSleepMs) : kMaxSleepMs;
        cv_.WaitFor(mu_, std::chrono::milliseconds(sleep_ms));  // the loop re-checks all
        continue;
      }
      batch.swap(queue_);
    }
    for (auto& next : batch) {
      // The drain overtakes whatever is still queued, in this batch or not.
      if (TakeDrainRequest()) manager_->BeginDrain();
      next(*manager_);
    }
  }
}

}  // namespace valet
