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
    MutexLock lock(mu_);
    stopping_ = true;
  }
  cv_.NotifyOne();
  thread_.join();
}

void HeartbeatWatchdog::Loop() {
  while (true) {
    {
      MutexLock lock(mu_);
      const auto until = std::chrono::steady_clock::now() + period_;
      while (!stopping_ && cv_.WaitUntil(mu_, until)) {
      }
      if (stopping_) return;
    }
    Sweep();
  }
}

void HeartbeatWatchdog::Sweep() {
  // The server itself is ending the streams.
  if (core_.draining() || core_.lot_stopped()) return;
  for (const CarSession& s : core_.sessions().TakeSilent(timeout_)) {
    auto tell_manager = [&] {
      core_.ToManager([car = s.car_id, epoch = s.epoch](ParkingManager& m) {
        m.OnSessionEnded(car, epoch, "heartbeat missed");
      });
    };
    if (s.handed_over) {
      // A car handed over to its user goes quiet as it is driven away: the
      // manager lets it leave the lot.
      if (s.sink) s.sink->Cancel();
      tell_manager();
      continue;
    }
    const std::string why = "no report for more than " + std::to_string(timeout_.count()) +
                            " ms (heartbeat_timeout_s)" +
                            (s.sink ? "" : " after the server started; the car did not reconnect");
    if (s.sink) s.sink->Cancel();
    Status q = core_.ledger().Quarantine(s.car_id, s.epoch, why);
    if (!q.ok()) {
      if (q.code() == Code::kAborted) {  // it reconnected while we swept
        spdlog::info("event=quarantine_skipped car={} why=\"{}\"", s.car_id, q.message());
      } else {
        spdlog::error("event=quarantine_failed car={} why=\"{}\"", s.car_id, q.message());
      }
      continue;
    }
    core_.PublishCarEvent(s.car_id, "lost", "reason=heartbeat_missed");
    tell_manager();
  }
}

}  // namespace valet::rpc
