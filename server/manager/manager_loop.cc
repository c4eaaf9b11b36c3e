#include "server/manager/manager_loop.h"

#include <algorithm>
#include <chrono>

namespace valet {

namespace {
// Upper bound on a sleep, so a clock that is not steady_clock cannot leave
// a timed check waiting long.
constexpr std::int64_t kMaxSleepMs = 200;
}  // namespace

ManagerLoop::ManagerLoop(ManagerClock clock) : clock_(std::move(clock)) {}

ManagerLoop::~ManagerLoop() { Stop(); }

void ManagerLoop::Start(std::unique_ptr<ParkingManager> manager) {
  manager_ = std::move(manager);
  thread_ = std::thread([this] { Run(); });
}

void ManagerLoop::Stop() {
  queue_.Close();
  if (thread_.joinable()) thread_.join();
  manager_.reset();
}

void ManagerLoop::Post(std::function<void(ParkingManager&)> event) {
  WorkQueue::Work work = [this, event = std::move(event)] { event(*manager_); };
  (void)queue_.Push(work);  // refused only after Stop: nobody is left to hear it
}

void ManagerLoop::BeginDrain() {
  drain_requested_ = true;
  queue_.Interrupt();  // after the flag: the loop looks at it before it waits again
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
    // CPU with a thousand cars (issue 15). An empty batch (the sleep ended,
    // or a drain was requested) goes round again.
    const std::int64_t sleep_ms =
        due ? std::clamp<std::int64_t>(*due - clock_(), 1, kMaxSleepMs) : kMaxSleepMs;
    std::optional<std::deque<WorkQueue::Work>> batch =
        queue_.TakeAll(std::chrono::milliseconds(sleep_ms));
    if (!batch) return;  // stopped, and nothing left
    for (WorkQueue::Work& next : *batch) {
      // The drain overtakes whatever is still queued, in this batch or not.
      if (TakeDrainRequest()) manager_->BeginDrain();
      next();
    }
  }
}

}  // namespace valet
