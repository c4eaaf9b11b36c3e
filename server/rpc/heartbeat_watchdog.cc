#include "server/rpc/heartbeat_watchdog.h"

#include <spdlog/spdlog.h>

#include <algorithm>

namespace valet::rpc {

HeartbeatWatchdog::HeartbeatWatchdog(RpcCore& core, std::chrono::milliseconds timeout)
    : core_(core), timeout_(timeout),
      period_(std::clamp(timeout / 4, std::chrono::milliseconds(1), std::chrono::milliseconds(100))),
      thread_([this] { Loop(); }) {}

HeartbeatWatchdog::~HeartbeatWatchdog() {
  {
    std::lock_guard lock(mu_);
    stopping_ = true;
  }
  cv_.notify_one();
  thread_.join();
}

void HeartbeatWatchdog::Loop() {
  std::unique_lock lock(mu_);
  while (!cv_.wait_for(lock, period_, [&] { return stopping_; })) {
    lock.unlock();
    Sweep();
    lock.lock();
  }
}

void HeartbeatWatchdog::Sweep() {
  if (core_.draining()) return;  // the server itself is ending the streams
  for (const CarSession& s : core_.sessions().TakeSilent(timeout_)) {
    const std::string why = "no report for more than " + std::to_string(timeout_.count()) +
                            " ms (heartbeat_timeout_s)" +
                            (s.sink ? "" : " after the server started; the car did not reconnect");
    if (s.sink) s.sink->Cancel();
    Status q = core_.ledger().Quarantine(s.car_id, why);
    if (!q.ok()) {
      spdlog::error("event=quarantine_failed car={} why=\"{}\"", s.car_id, q.message());
      continue;
    }
    core_.PublishCarEvent(s.car_id, "lost", "reason=heartbeat_missed");
  }
}

}  // namespace valet::rpc
