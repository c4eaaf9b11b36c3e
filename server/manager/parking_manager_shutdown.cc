// The lot's ordered shutdown (docs/design.md, "The user story"): no new
// grants; cars in motion stop at their next vertex; once every car is at
// rest — or the deadline passes — every car is told to shut down and the lot
// is stopped.
// Started by an operator, or by an obstruction that outlasts the lot's
// obstruction_timeout_s.
//
// At rest: no reserved vertex of its grant still ahead, or standing still on
// its own (obstructed, paused, faulted — it cannot reach a vertex, and it is
// not moving). Cars that are not connected cannot be told or waited for:
// they are named as lost.
#include <algorithm>
#include <cmath>

#include "server/manager/parking_manager.h"

namespace valet {

namespace {

std::string Join(const std::vector<std::string>& items) {
  if (items.empty()) return "-";
  std::string out;
  for (const std::string& item : items) out += (out.empty() ? "" : ",") + item;
  return out;
}

std::string Seconds(std::int64_t ms) {
  return std::to_string(ms / 1000) + "." + std::to_string((ms % 1000) / 100) + "s";
}

}  // namespace

Result<ShutdownOutcome> ParkingManager::Shutdown(const std::string& reason) {
  if (draining_) return DrainingRefusal();
  const SaveOnReturn save(*this);
  if (shutdown_) {
    return Status::FailedPrecondition("the lot is already shut down (ordered shutdown for: " +
                                      shutdown_->reason + ")");
  }
  ShutdownOutcome outcome;
  BeginShutdown("operator", reason, &outcome);
  return outcome;
}

void ParkingManager::BeginShutdown(const std::string& cause, const std::string& reason,
                                   ShutdownOutcome* outcome) {
  const std::int64_t now = clock_();
  shutdown_ = ShutdownState{reason, now + options_.shutdown_deadline_ms};
  Audit(AuditKind::kShutdownBegin, std::nullopt, std::nullopt,
        "cause=" + cause + " reason=" + reason +
            " deadline_ms=" + std::to_string(options_.shutdown_deadline_ms));
  ShutdownOutcome out;
  out.deadline_ms = shutdown_->deadline;
  out.requests_withdrawn = port_.StopNewGrants(reason);
  // Each request leaves the saved queue with its pickup_cancelled row.
  const std::deque<PickupRequest> cancelled = pickups_.requests();
  for (const PickupRequest& r : cancelled) {
    pickups_.Remove(r.id);
    Audit(AuditKind::kPickupCancelled, r.car_id, std::nullopt,
          "pickup=" + std::to_string(r.id) + " reason=lot shutdown");
  }
  const LotView view = port_.View();
  for (const auto& [id, car] : view.cars) {
    if (!car.connected) continue;
    ++out.cars_connected;
    if (car.ahead.empty()) continue;
    // An obstructed car is told too: if its way clears it goes no further
    // than its next vertex.
    port_.Tell(id, CarCommand::kStopAtNextVertex, "lot shutdown: " + reason);
    out.stopping.push_back(id);
  }
  if (outcome != nullptr) *outcome = out;
  CheckShutdown();
}

void ParkingManager::CheckObstructions() {
  if (shutdown_) return;
  const std::int64_t now = clock_();
  const auto timeout_ms =
      static_cast<std::int64_t>(std::llround(lot_.policy().obstruction_timeout_s * 1000));
  for (const auto& [id, car] : cars_) {
    if (!car.connected || !car.obstructed_since) continue;
    const std::int64_t waited = now - *car.obstructed_since;
    if (waited <= timeout_ms) continue;
    BeginShutdown("obstruction",
                  id + " obstructed at vertex " + std::to_string(car.obstructed_at) + " for " +
                      Seconds(waited) + " (obstruction_timeout_s " +
                      Seconds(timeout_ms) + ")",
                  nullptr);
    return;
  }
}

void ParkingManager::CheckShutdown() {
  if (!shutdown_ || stopped_) return;
  const LotView view = port_.View();
  std::vector<std::string> moving;
  for (const auto& [id, car] : view.cars) {
    if (!car.connected || car.ahead.empty() || car.halted) continue;
    moving.push_back(id + "@" + std::to_string(car.vertex) + "->" +
                     std::to_string(car.ahead.front()));
  }
  if (moving.empty() || clock_() >= shutdown_->deadline) FinishShutdown(view, moving);
}

void ParkingManager::FinishShutdown(const LotView& view,
                                    const std::vector<std::string>& not_at_rest) {
  stopped_ = true;
  std::vector<std::string> at_rest;
  std::vector<std::string> halted;
  std::vector<std::string> lost;
  std::vector<std::string> told;
  for (const auto& [id, car] : view.cars) {
    if (!car.connected) {
      lost.push_back(id + "@" + std::to_string(car.vertex));
      continue;
    }
    told.push_back(id);
    if (!car.ahead.empty() && car.halted) halted.push_back(id + "@" + std::to_string(car.vertex));
    if (car.ahead.empty()) at_rest.push_back(id + "@" + std::to_string(car.vertex));
  }
  Audit(AuditKind::kShutdownDone, std::nullopt, std::nullopt,
        "reason=" + shutdown_->reason + " at_rest=" + Join(at_rest) + " halted=" + Join(halted) +
            " lost=" + Join(lost) + " not_at_rest=" + Join(not_at_rest) +
            (not_at_rest.empty() ? "" : " deadline_passed=1"));
  port_.LotStopped();
  for (const std::string& id : told) {
    port_.Tell(id, CarCommand::kShutdown, "lot shutdown: " + shutdown_->reason);
  }
}

void ParkingManager::Tick() {
  if (draining_) return;
  const SaveOnReturn save(*this);
  CheckObstructions();
  CheckShutdown();
  RetryDue();
  if (options_.sweep_ms > 0 && SomethingWaits() && clock_() >= last_sweep_ + options_.sweep_ms) {
    Sweep();
  }
}

std::optional<std::int64_t> ParkingManager::NextDeadline() const {
  if (stopped_ || draining_) return std::nullopt;
  if (shutdown_) return shutdown_->deadline;
  std::optional<std::int64_t> next;
  for (const auto& [id, car] : cars_) {
    if (!car.retry || !car.retry->not_before) continue;
    next = next ? std::min(*next, *car.retry->not_before) : *car.retry->not_before;
  }
  const auto timeout_ms =
      static_cast<std::int64_t>(std::llround(lot_.policy().obstruction_timeout_s * 1000));
  for (const auto& [id, car] : cars_) {
    if (!car.connected || !car.obstructed_since) continue;
    const std::int64_t due = *car.obstructed_since + timeout_ms + 1;
    next = next ? std::min(*next, due) : due;
  }
  if (options_.sweep_ms > 0 && SomethingWaits()) {
    const std::int64_t due = last_sweep_ + options_.sweep_ms;
    next = next ? std::min(*next, due) : due;
  }
  return next;
}

}  // namespace valet
