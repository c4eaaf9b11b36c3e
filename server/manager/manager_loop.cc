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
    std::lock_guard lock(mu_);
    stopping_ = true;
  }
  cv_.notify_one();
  thread_.join();
}

void ManagerLoop::Post(std::function<void(ParkingManager&)> event) {
  {
    std::lock_guard lock(mu_);
    queue_.push_back(std::move(event));
  }
  cv_.notify_one();
}

void ManagerLoop::BeginDrain() {
  {
    std::lock_guard lock(mu_);
    queue_.push_front([](ParkingManager& m) { m.BeginDrain(); });
  }
  cv_.notify_one();
}

void ManagerLoop::Run() {
  std::unique_lock lock(mu_);
  while (true) {
    // Timed checks first, so a steady stream of reports cannot starve them.
    const std::optional<std::int64_t> due = manager_->NextDeadline();
    if (due && clock_() >= *due) {
      lock.unlock();
      manager_->Tick();
      lock.lock();
      continue;
    }
    if (!queue_.empty()) {
      auto next = std::move(queue_.front());
      queue_.pop_front();
      lock.unlock();
      next(*manager_);
      lock.lock();
      continue;
    }
    if (stopping_) return;
    const std::int64_t sleep_ms =
        due ? std::clamp<std::int64_t>(*due - clock_(), 1, kMaxSleepMs) : kMaxSleepMs;
    cv_.wait_for(lock, std::chrono::milliseconds(sleep_ms),
                 [&] { return stopping_ || !queue_.empty(); });
  }
}

}  // namespace valet
