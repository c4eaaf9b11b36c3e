// When a mission cannot start, and when the server drains (issue 21).
//
// A failed automatic dispatch is not retried on every event that follows —
// under load that was a busy loop writing a dispatch_failed row per attempt.
// The car waits until something it may depend on changes (it reconnects, a
// charging station, parking spot or pick-up vertex frees) or its backoff
// passes (retry_min_ms doubling to retry_max_ms), and the row is written
// once per cause: a new mission, status code or message.
#include <algorithm>

#include "server/manager/parking_manager.h"

namespace valet {

Status ParkingManager::DrainingRefusal() {
  return Status::Unavailable("valet-server is shutting down; retry against the restarted server");
}

void ParkingManager::BeginDrain() { draining_ = true; }

void ParkingManager::DispatchFailed(const std::string& car_id, Car& car, Phase phase,
                                    VertexId target, const Status& why) {
  const std::string mission(PhaseName(phase));
  const std::string cause =
      mission + " " + std::string(CodeName(why.code())) + " " + why.message();
  Car::Retry& retry = car.retry ? *car.retry : car.retry.emplace();
  const int doublings = std::min(retry.failures, 16);  // no overflow; the cap applies first
  ++retry.failures;
  const std::int64_t backoff =
      std::min(options_.retry_max_ms, options_.retry_min_ms << doublings);
  retry.not_before = clock_() + backoff;
  if (retry.cause == cause) return;  // audited already: same mission, same reason
  retry.cause = cause;
  Audit(AuditKind::kDispatchFailed, car_id, target,
        "mission=" + mission + " why=" + why.message() + " retry_in_ms=" + std::to_string(backoff));
}

bool ParkingManager::MayRetry(const Car& car) const {
  return !car.retry || !car.retry->not_before || clock_() >= *car.retry->not_before;
}

void ParkingManager::RetrySoon() {
  for (auto& [id, car] : cars_) {
    if (car.retry) car.retry->not_before.reset();
  }
}

// Backoffs that ran out make their cars eligible again and are cleared, so a
// car the next Reconcile cannot try (nothing free) does not keep the
// manager's clock due.
void ParkingManager::RetryDue() {
  if (shutdown_) return;
  const std::int64_t now = clock_();
  bool due = false;
  for (auto& [id, car] : cars_) {
    if (!car.retry || !car.retry->not_before || *car.retry->not_before > now) continue;
    car.retry->not_before.reset();
    due = true;
  }
  if (due) Reconcile();
}

}  // namespace valet
