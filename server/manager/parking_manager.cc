// The user story's decisions: drop-off, charging, parking, pick-up and
// hand-over. The ordered shutdown is in parking_manager_shutdown.cc.
#include "server/manager/parking_manager.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace valet {

namespace {

std::string Fraction(double value) {
  if (value < 0) return "unknown";
  char text[16];
  std::snprintf(text, sizeof text, "%.2f", value);
  return text;
}

std::string Who(const std::optional<std::string>& car_id) { return car_id ? *car_id : "any"; }

}  // namespace

ParkingManager::ParkingManager(const Lot& lot, FleetPort& port, ManagerClock clock,
                               ManagerOptions options)
    : lot_(lot), port_(port), clock_(std::move(clock)), options_(options) {}

ParkingManager::Car& ParkingManager::Track(const std::string& car_id) {
  auto [it, fresh] = cars_.try_emplace(car_id);
  if (fresh) it->second.since = clock_();
  return it->second;
}

void ParkingManager::SetPhase(const std::string& /*car_id*/, Car& car, Phase phase,
                              VertexId target) {
  // A staged car keeps its request from the staging drive to the spot.
  const bool arrived_staged = car.phase == Phase::kToParking && phase == Phase::kParked;
  if (!arrived_staged) car.staged_for.reset();
  car.phase = phase;
  car.target = target;
  car.since = clock_();
  if (Ready(phase)) car.ready_since = car.since;
  if (phase != Phase::kToPickup && phase != Phase::kHandedOver) car.pickup.reset();
}

void ParkingManager::Audit(AuditKind kind, const std::optional<std::string>& car_id,
                           std::optional<VertexId> vertex, const std::string& detail) {
  port_.Audit(kind, car_id, vertex, detail, TakeStateChange());
}

std::optional<Phase> ParkingManager::PhaseOf(const std::string& car_id) const {
  auto it = cars_.find(car_id);
  if (it == cars_.end()) return std::nullopt;
  return it->second.phase;
}

std::optional<VertexId> ParkingManager::TargetOf(const std::string& car_id) const {
  auto it = cars_.find(car_id);
  if (it == cars_.end() || it->second.target == 0) return std::nullopt;
  return it->second.target;
}

// ---- Car reports

void ParkingManager::OnEntered(const std::string& car_id, Epoch epoch, VertexId vertex,
                               double battery, bool resumed) {
  if (draining_) return;
  const SaveOnReturn save(*this);
  const bool known = cars_.count(car_id) != 0;
  Car& car = Track(car_id);
  car.epoch = epoch;
  car.vertex = vertex;
  car.battery = battery;
  car.connected = true;
  car.obstructed_since.reset();
  if (car.retry) car.retry->not_before.reset();  // reconnected: a failed dispatch may go now
  if (shutdown_) return CheckShutdown();  // no new missions; it may come to rest
  if (known && resumed) {  // its mission goes on where it was
    if (car.restored) ContinueMission(car_id, car);
    RecheckStallsBehind(car_id);
    return Reconcile();
  }
  SetPhase(car_id, car, Phase::kIdle, 0);
  const LotView view = port_.View();
  const CarView* seen = view.Find(car_id);
  if (seen != nullptr && !seen->ahead.empty()) {
    // Resumed in the middle of a grant the manager did not give (it
    // restarted): the grant's target says what the mission was.
    const VertexId target = seen->ahead.back();
    const Vertex* v = lot_.Find(target);
    const Role role = v == nullptr ? Role::kNone : v->role;
    if (role == Role::kParking) SetPhase(car_id, car, Phase::kToParking, target);
    if (role == Role::kCharging) SetPhase(car_id, car, Phase::kToCharging, target);
    return;
  }
  Adopt(car_id, car, vertex, view);
  RecheckStallsBehind(car_id);
  Reconcile();
}

// A stall is announced when its row commits, and a car's resync commits the
// row before the car's session is registered: the manager may look at the
// stall while its blocker still seems offline, and nothing else brings the
// stall back. So a blocker seen offline is looked at again when it is back.
void ParkingManager::RecheckStallsBehind(const std::string& car_id) {
  if (offline_blockers_.count(car_id) > 0) ResolveBlockages(port_.View());
}

// A car at rest on `vertex` that is on no mission: what its place means.
void ParkingManager::Adopt(const std::string& car_id, Car& car, VertexId vertex,
                           const LotView& view) {
  const Vertex* v = lot_.Find(vertex);
  switch (v == nullptr ? Role::kNone : v->role) {
    case Role::kDropoff:
      if (options_.auto_dropoff) {
        Audit(AuditKind::kDropoff, car_id, vertex, "by=car battery=" + Fraction(car.battery));
        (void)Decide(car_id, car, view);  // a failure is audited; the operator may retry
      }
      return;
    case Role::kParking:
      SetPhase(car_id, car, Phase::kParked, 0);
      return;
    case Role::kCharging:
      StartCharging(car_id, car);
      return;
    case Role::kPickup:
      // Left there on no mission (an operator drove it there): it is ready,
      // as a parked car is — a user can be handed it where it stands
      // (ServeInPlace), and make_room can move it aside — rather than a car
      // nobody may move standing on the vertex every hand-over needs.
      SetPhase(car_id, car, Phase::kParked, 0);
      return;
    case Role::kNone:
      return;
  }
}

void ParkingManager::OnArrived(const std::string& car_id, VertexId vertex) {
  if (draining_) return;
  const SaveOnReturn save(*this);
  auto it = cars_.find(car_id);
  if (it == cars_.end()) return;
  Car& car = it->second;
  car.vertex = vertex;
  if (shutdown_) return CheckShutdown();
  if (OnTheWay(car.phase) && vertex == car.target) {
    ArrivedAtTarget(car_id, car);
    return Reconcile();
  }
  if (car.phase != Phase::kIdle) return;
  const Vertex* v = lot_.Find(vertex);
  if (v == nullptr || v->role == Role::kNone) return;
  const LotView view = port_.View();
  const CarView* seen = view.Find(car_id);
  if (seen == nullptr || !seen->ahead.empty()) return;  // only passing through
  Adopt(car_id, car, vertex, view);
  Reconcile();
}

// The phase changes before mission_done is written, so the mission's saved
// row changes in that row's transaction.
void ParkingManager::ArrivedAtTarget(const std::string& car_id, Car& car) {
  const VertexId at = car.target;
  const std::string done = "mission=" + std::string(PhaseName(car.phase));
  switch (car.phase) {
    case Phase::kToCharging:
      SetPhase(car_id, car, Phase::kCharging, 0);
      Audit(AuditKind::kMissionDone, car_id, at, done);
      StartCharging(car_id, car);
      return;
    case Phase::kToParking:
      if (car.resume_target) return Resume(car_id, car);
      SetPhase(car_id, car, Phase::kParked, 0);
      Audit(AuditKind::kMissionDone, car_id, at, done);
      return;
    case Phase::kToPickup: {
      const PickupId pickup = car.pickup ? car.pickup->id : 0;
      const auto request = car.pickup;
      SetPhase(car_id, car, Phase::kHandedOver, at);
      car.pickup = request;
      Audit(AuditKind::kMissionDone, car_id, at, done);
      Audit(AuditKind::kHandover, car_id, at, "pickup=" + std::to_string(pickup));
      // The session registry marks the car handed over before the command
      // goes out, so its stream closing next is the user driving off.
      port_.Tell(car_id, CarCommand::kHandOver,
                 "pick-up request " + std::to_string(pickup) + ": the user takes over");
      return;
    }
    default:
      Audit(AuditKind::kMissionDone, car_id, at, done);
      return;
  }
}

void ParkingManager::StartCharging(const std::string& car_id, Car& car) {
  const double charged = lot_.policy().battery_charged;
  SetPhase(car_id, car, Phase::kCharging, 0);
  if (car.battery >= charged) return Charged(car_id, car);
  Audit(AuditKind::kChargeStart, car_id, car.vertex,
        "battery=" + Fraction(car.battery) + " until=" + Fraction(charged));
  port_.Tell(car_id, CarCommand::kCharge,
             "charge until battery_charged " + Fraction(charged));
}

void ParkingManager::OnBattery(const std::string& car_id, double battery) {
  if (draining_) return;
  const SaveOnReturn save(*this);
  auto it = cars_.find(car_id);
  if (it == cars_.end()) return;
  Car& car = it->second;
  car.battery = battery;
  if (car.phase == Phase::kCharging && battery >= lot_.policy().battery_charged) {
    Charged(car_id, car);
    Reconcile();
  }
}

// Charged: to pick-up if a user is waiting, else to parking, else it rests
// at the charger, ready.
void ParkingManager::Charged(const std::string& car_id, Car& car) {
  Audit(AuditKind::kCharged, car_id, car.vertex, "battery=" + Fraction(car.battery));
  SetPhase(car_id, car, Phase::kCharged, 0);
  if (shutdown_) return;
  const LotView view = port_.View();
  ServePickups(view);
  if (car.phase != Phase::kCharged) return;
  if (auto spot = FreeTarget(Role::kParking, car.vertex, view)) {
    (void)Send(car_id, car, Phase::kToParking, *spot, "charged; to parking");
  }
}

void ParkingManager::OnDeparted(const std::string& car_id, VertexId vertex) {
  if (draining_) return;
  const SaveOnReturn save(*this);
  auto it = cars_.find(car_id);
  if (it != cars_.end() && it->second.phase == Phase::kHandedOver &&
      vertex == it->second.target) {
    DrivenAway(car_id, it->second, "it left the pick-up vertex's radius");
  }
  if (shutdown_) return CheckShutdown();
  if (const Vertex* v = lot_.Find(vertex); v != nullptr && v->role != Role::kNone) RetrySoon();
  Reconcile();  // a vertex was freed
}

void ParkingManager::OnObstruction(const std::string& car_id, VertexId vertex, bool cleared) {
  if (draining_) return;
  const SaveOnReturn save(*this);
  auto it = cars_.find(car_id);
  if (it == cars_.end()) return;
  Car& car = it->second;
  if (cleared) {
    car.obstructed_since.reset();
  } else if (!car.obstructed_since) {
    car.obstructed_since = clock_();
    car.obstructed_at = vertex;
  }
  if (shutdown_) return CheckShutdown();
  CheckObstructions();
}

void ParkingManager::OnStopping(const std::string& /*car_id*/, VertexId /*vertex*/) {
  const SaveOnReturn save(*this);
  if (shutdown_ && !draining_) CheckShutdown();
}

void ParkingManager::OnSessionEnded(const std::string& car_id, Epoch epoch,
                                    const std::string& why) {
  if (draining_) return;
  const SaveOnReturn save(*this);
  auto it = cars_.find(car_id);
  if (it == cars_.end() || it->second.epoch != epoch) return;  // an older session
  Car& car = it->second;
  car.connected = false;
  car.obstructed_since.reset();  // a lost car's obstruction is not known any more
  if (car.phase == Phase::kHandedOver) {
    DrivenAway(car_id, car, "its session ended after hand_over (" + why + ")");
  }
  if (shutdown_) return CheckShutdown();
  Reconcile();
}

void ParkingManager::DrivenAway(const std::string& car_id, Car& car, const std::string& how) {
  const VertexId at = car.target;
  if (Status left = port_.Leave(car_id, car.epoch, "driven away by its user: " + how);
      !left.ok()) {
    Audit(AuditKind::kLeaveFailed, car_id, at, "why=" + left.message());
  }
  cars_.erase(car_id);
  RetrySoon();  // its pick-up vertex is free
}

void ParkingManager::OnOperatorDispatch(const std::string& car_id, VertexId target) {
  if (draining_) return;
  const SaveOnReturn save(*this);
  auto it = cars_.find(car_id);
  if (it == cars_.end()) return;
  Car& car = it->second;
  car.operator_target = target;
  car.resume_target.reset();
  if (car.phase == Phase::kIdle) return;
  const Phase was = car.phase;
  const VertexId was_target = car.target;
  if (car.pickup && car.phase == Phase::kToPickup) {
    pickups_.Requeue(*car.pickup);  // the user still waits; another car serves them
  }
  SetPhase(car_id, car, Phase::kIdle, 0);
  Audit(AuditKind::kMissionCancelled, car_id,
        was_target == 0 ? std::nullopt : std::optional(was_target),
        "mission=" + std::string(PhaseName(was)) + " reason=operator SendCar to " +
            std::to_string(target));
  Reconcile();
}

void ParkingManager::OnLotChanged() {
  if (draining_) return;
  const SaveOnReturn save(*this);
  if (shutdown_) return CheckShutdown();
  RetrySoon();  // what a failed dispatch waited for may be there now
  Reconcile();
}

void ParkingManager::OnResynced(const std::string& car_id, VertexId vertex,
                                const std::string& why) {
  if (draining_) return;
  const SaveOnReturn save(*this);
  auto it = cars_.find(car_id);
  if (it == cars_.end()) return;
  Car& car = it->second;
  car.vertex = vertex;
  car.resume_target.reset();
  car.obstructed_since.reset();
  if (shutdown_) return CheckShutdown();
  if (OnTheWay(car.phase)) {
    const Phase was = car.phase;
    const VertexId was_target = car.target;
    if (car.pickup && car.phase == Phase::kToPickup) pickups_.Requeue(*car.pickup);
    SetPhase(car_id, car, Phase::kIdle, 0);
    Audit(AuditKind::kMissionCancelled, car_id,
          was_target == 0 ? std::nullopt : std::optional(was_target),
          "mission=" + std::string(PhaseName(was)) + " reason=resync on " + std::to_string(vertex) +
              " (" + why + ")");
  }
  // Parked or charging before: the place it is found on says what it is now.
  SetPhase(car_id, car, Phase::kIdle, 0);
  Adopt(car_id, car, vertex, port_.View());
  RecheckStallsBehind(car_id);
  Reconcile();
}

// ---- Operator requests

Result<DropOffOutcome> ParkingManager::DropOff(const std::string& car_id) {
  if (draining_) return DrainingRefusal();
  const SaveOnReturn save(*this);
  if (shutdown_) {
    return Status::FailedPrecondition("the lot is shutting down (" + shutdown_->reason +
                                      "); no new missions");
  }
  const LotView view = port_.View();
  const CarView* seen = view.Find(car_id);
  if (seen == nullptr) return Status::NotFound("unknown car '" + car_id + "'; see ListCars");
  if (!seen->connected) {
    return Status::FailedPrecondition(car_id + " is not connected; it cannot be sent anywhere "
                                               "until it reopens Fleet.Drive");
  }
  const Vertex* at = lot_.Find(seen->vertex);
  if (at == nullptr || at->role != Role::kDropoff) {
    return Status::FailedPrecondition(
        car_id + " stands on vertex " + std::to_string(seen->vertex) + " (" +
        std::string(RoleName(at == nullptr ? Role::kNone : at->role)) +
        "), not on a drop-off vertex; drive it to drop-off first");
  }
  if (!seen->ahead.empty()) {
    return Status::FailedPrecondition(car_id + " is driving a grant; drop it off once it stands");
  }
  Car& car = Track(car_id);
  if (car.phase != Phase::kIdle && car.phase != Phase::kAwaitingSpace) {
    return Status::FailedPrecondition(car_id + " is already " + std::string(PhaseName(car.phase)) +
                                      (car.target ? " (target " + std::to_string(car.target) + ")"
                                                  : std::string()));
  }
  car.vertex = seen->vertex;
  car.retry.reset();  // the operator asks now: a failure is theirs to see, audited afresh
  Audit(AuditKind::kDropoff, car_id, seen->vertex, "by=operator battery=" + Fraction(car.battery));
  return Decide(car_id, car, view);
}

Result<DropOffOutcome> ParkingManager::Decide(const std::string& car_id, Car& car,
                                              const LotView& view) {
  const Policy& policy = lot_.policy();
  const bool low = car.battery >= 0 && car.battery < policy.battery_low;
  std::optional<VertexId> charger =
      low ? FreeTarget(Role::kCharging, car.vertex, view) : std::nullopt;
  std::optional<VertexId> spot =
      charger ? std::nullopt : FreeTarget(Role::kParking, car.vertex, view);
  if (!charger && !spot) {
    if (car.phase != Phase::kAwaitingSpace) {
      SetPhase(car_id, car, Phase::kAwaitingSpace, 0);
      Audit(AuditKind::kDropoffWait, car_id, car.vertex,
            std::string("battery=") + Fraction(car.battery) +
                (low ? " reason=no free charging station or parking spot"
                     : " reason=no free parking spot") +
                "; the car waits at drop-off until one frees");
    }
    return DropOffOutcome{Phase::kAwaitingSpace, 0};
  }
  const Phase phase = charger ? Phase::kToCharging : Phase::kToParking;
  const VertexId target = charger ? *charger : *spot;
  const std::string why =
      charger ? "drop-off: battery " + Fraction(car.battery) + " < battery_low " +
                    Fraction(policy.battery_low) + "; to charging"
              : std::string("drop-off: to parking") +
                    (low ? " (battery low, no charging station free)" : "");
  if (Status sent = Send(car_id, car, phase, target, why); !sent.ok()) {
    // A car already waiting at drop-off keeps waiting (its retry comes with
    // the backoff); a fresh drop-off is left to the operator's next try.
    if (car.phase != Phase::kAwaitingSpace) SetPhase(car_id, car, Phase::kIdle, 0);
    return sent;
  }
  return DropOffOutcome{phase, target};
}

Status ParkingManager::Send(const std::string& car_id, Car& car, Phase phase, VertexId target,
                            const std::string& why, const PickupRequest* serving) {
  // What the periodic check finds, no event announced: the row says so,
  // so a missing event shows in the audit and in sweep_dispatches.
  const std::string reason = sweeping_ ? why + " (found by the periodic check)" : why;
  if (Status sent = port_.Dispatch(car_id, target, reason); !sent.ok()) {
    DispatchFailed(car_id, car, phase, target, sent);
    return sent;
  }
  if (sweeping_) ++sweep_dispatches_;
  car.retry.reset();
  SetPhase(car_id, car, phase, target);
  if (serving != nullptr) {
    car.pickup = *serving;
    pickups_.Remove(serving->id);
  }
  Audit(AuditKind::kDispatch, car_id, target,
        "mission=" + std::string(PhaseName(phase)) + " reason=" + reason);
  return Status::Ok();
}

Result<PickupOutcome> ParkingManager::RequestPickup(const std::optional<std::string>& car_id) {
  if (draining_) return DrainingRefusal();
  const SaveOnReturn save(*this);
  if (shutdown_) {
    return Status::FailedPrecondition("the lot is shutting down (" + shutdown_->reason +
                                      "); no new missions");
  }
  if (car_id) {
    const LotView view = port_.View();
    if (view.Find(*car_id) == nullptr) {
      return Status::NotFound("unknown car '" + *car_id + "' (or it has left the lot); see ListCars");
    }
    const Car& car = Track(*car_id);
    if (car.phase == Phase::kToPickup || car.phase == Phase::kHandedOver) {
      return Status::FailedPrecondition(*car_id + " is already " +
                                        std::string(PhaseName(car.phase)) + " at pick-up vertex " +
                                        std::to_string(car.target));
    }
    if (pickups_.Names(*car_id)) {
      return Status::FailedPrecondition("a pick-up of " + *car_id + " is already queued");
    }
  }
  const PickupRequest request = pickups_.Add(car_id, clock_());
  Audit(AuditKind::kPickupRequest, car_id, std::nullopt,
        "pickup=" + std::to_string(request.id) + " car=" + Who(car_id));
  ServePickups(port_.View());
  if (const int position = pickups_.PositionOf(request.id); position > 0) {
    Audit(AuditKind::kPickupQueued, car_id, std::nullopt,
          "pickup=" + std::to_string(request.id) + " position=" + std::to_string(position) +
              " reason=" +
              (car_id ? *car_id + " is not ready or no pick-up vertex is free"
                      : std::string("no ready car or no pick-up vertex is free")));
    return PickupOutcome{request.id, std::nullopt, 0, position};
  }
  for (const auto& [id, car] : cars_) {
    // kHandedOver: it stood on the pick-up vertex already (ServeInPlace).
    if ((car.phase == Phase::kToPickup || car.phase == Phase::kHandedOver) && car.pickup &&
        car.pickup->id == request.id) {
      return PickupOutcome{request.id, id, car.target, 0};
    }
  }
  return Status::Internal("pick-up request " + std::to_string(request.id) +
                          " was neither served nor queued");
}

// ---- Serving what waits

void ParkingManager::Reconcile() {
  if (shutdown_ || stopped_ || draining_) return;
  if (!unresolved_.empty()) ResolveBlockages(port_.View());  // a spot may have freed
  const bool waiting = std::any_of(cars_.begin(), cars_.end(), [](const auto& entry) {
    return entry.second.phase == Phase::kAwaitingSpace || entry.second.phase == Phase::kCharged;
  });
  if (pickups_.empty() && !waiting) return;
  const LotView view = port_.View();
  // Users at pick-up first: they wait in person.
  ServePickups(view);
  ServeAwaitingSpace(view);
}

void ParkingManager::ServeAwaitingSpace(const LotView& view) {
  // Oldest first: cars wait at drop-off in the order they were left there.
  std::vector<std::pair<std::int64_t, std::string>> order;
  for (const auto& [id, car] : cars_) {
    if (car.connected && (car.phase == Phase::kAwaitingSpace || car.phase == Phase::kCharged)) {
      order.emplace_back(car.since, id);
    }
  }
  std::sort(order.begin(), order.end());
  for (const auto& [since, id] : order) {
    Car& car = cars_.at(id);
    const CarView* seen = view.Find(id);
    if (seen == nullptr || !seen->ahead.empty() || !MayRetry(car)) continue;
    if (car.phase == Phase::kAwaitingSpace) {
      (void)Decide(id, car, view);
    } else if (auto spot = FreeTarget(Role::kParking, car.vertex, view)) {
      // A charged car does not rest at a charger while a parking spot is free.
      (void)Send(id, car, Phase::kToParking, *spot, "charged; a parking spot freed");
    }
  }
}

// ---- Stalls and deadlocks

void ParkingManager::OnStall() {
  const SaveOnReturn save(*this);
  if (shutdown_ || stopped_ || draining_) return;
  ResolveBlockages(port_.View());
}

void ParkingManager::ResolveBlockages(const LotView& view) {
  std::set<std::string> still;
  std::set<std::string> offline;
  // A stall behind a car that stands with no plan: move that car aside.
  for (const StallView& stall : view.stalls) {
    auto it = cars_.find(stall.blocker);
    if (it == cars_.end()) continue;  // an operator block, or a lost car: the operator's
    Car& car = it->second;
    const CarView* seen = view.Find(stall.blocker);
    if (car.phase == Phase::kIdle && seen != nullptr && seen->ahead.empty() &&
        seen->waiting.empty()) {
      // At rest on no mission (an operator's request for it was given up):
      // its place says what it is, as when it enters there.
      Adopt(stall.blocker, car, seen->vertex, view);
    }
    // Only cars the manager parked (parked, or charged and resting): a car
    // charging, awaiting space or driven by its own client is not moved for
    // others; the stall row tells the operator.
    // A car that blocks with the vertex behind it (it has just arrived and
    // not yet reported leaving the one before) frees it by itself; sending
    // it aside now would take it back through that vertex (rules.h R6).
    const bool movable = seen != nullptr && seen->connected && !seen->halted &&
                         seen->ahead.empty() && seen->waiting.empty() && Ready(car.phase) &&
                         seen->vertex == stall.at;
    if (!movable) {
      if (seen == nullptr || !seen->connected) offline.insert(stall.blocker);
      continue;
    }
    const std::string key = "stall " + stall.car_id + " " + stall.blocker;
    std::set<VertexId> clear(stall.path.begin(), stall.path.end());
    const std::string why = "make room for " + stall.car_id + ", whose request waits for vertex " +
                            std::to_string(stall.at);
    if (!MakeRoom(stall.blocker, car, clear, why, false, view)) {
      still.insert(key);
      if (unresolved_.count(key) == 0) {
        Audit(AuditKind::kMakeRoomFailed, stall.blocker, stall.at,
              "for=" + stall.car_id +
                  " why=no free parking spot off the waiting path; the "
                  "operator must move a car");
      }
    }
  }
  // A ring of standing cars waiting for each other (e.g. two cars sent to
  // each other's spot): one gives up its request, goes aside, asks again.
  for (const std::vector<std::string>& cycle : view.deadlocks) {
    std::set<VertexId> clear;
    for (const std::string& id : cycle) {
      if (const CarView* seen = view.Find(id)) {
        clear.insert(seen->vertex);
        clear.insert(seen->waiting.begin(), seen->waiting.end());
      }
    }
    std::string ring;
    for (const std::string& id : cycle) ring += (ring.empty() ? "" : " -> ") + id;
    bool moved = false;
    for (const std::string& id : cycle) {
      auto it = cars_.find(id);
      const CarView* seen = view.Find(id);
      if (it == cars_.end() || seen == nullptr || !seen->connected || seen->halted ||
          !seen->ahead.empty() || seen->waiting.empty()) {
        continue;
      }
      // Only a request the server made for it (a mission, or an operator's
      // SendCar) is given up; a car's own ReservePath is its client's to withdraw.
      const Car& c = it->second;
      const VertexId wants = seen->waiting.back();
      if (!(OnTheWay(c.phase) && c.target == wants) && c.operator_target != wants) continue;
      if (MakeRoom(id, it->second, clear, "break the deadlock " + ring, true, view)) {
        moved = true;
        break;
      }
    }
    const std::string key = "deadlock " + ring;
    if (!moved) {
      still.insert(key);
      if (unresolved_.count(key) == 0) {
        Audit(AuditKind::kMakeRoomFailed, cycle.front(), std::nullopt,
              "cycle=" + ring +
                  " why=no car of the cycle can be moved to a free parking spot; "
                  "the operator must move a car");
      }
    }
  }
  unresolved_ = std::move(still);
  offline_blockers_ = std::move(offline);
}

bool ParkingManager::MakeRoom(const std::string& car_id, Car& car,
                              const std::set<VertexId>& keep_clear, const std::string& why,
                              bool withdraw, const LotView& view) {
  const CarView* seen = view.Find(car_id);
  if (seen == nullptr) return false;
  car.vertex = seen->vertex;
  std::optional<VertexId> spot = FreeTarget(Role::kParking, car.vertex, view, keep_clear);
  // Every parking spot taken: a free charging station will do for a car
  // moved out of a stall (it charges there, and goes back to parking once
  // charged and a spot frees). Not for a car of a ring, which asks for its
  // old target again when it arrives aside.
  Phase aside = Phase::kToParking;
  if (!spot && !withdraw) {
    spot = FreeTarget(Role::kCharging, car.vertex, view, keep_clear);
    aside = Phase::kToCharging;
  }
  if (!spot) return false;
  std::optional<VertexId> resume;
  const Phase resume_phase = car.phase;
  if (withdraw) {
    resume = seen->waiting.back();
    if (Status given_up = port_.Withdraw(car_id, "make_room: " + why); !given_up.ok()) {
      Audit(AuditKind::kMakeRoomFailed, car_id, car.vertex, "why=" + given_up.message());
      return false;
    }
  }
  Audit(AuditKind::kMakeRoom, car_id, *spot,
        "from=" + std::to_string(car.vertex) + " reason=" + why +
            (resume ? " then=" + std::to_string(*resume) : std::string()));
  if (!Send(car_id, car, aside, *spot, why).ok()) {
    if (resume) {
      (void)port_.Dispatch(car_id, *resume, "asked again: make_room failed");
    }
    return false;
  }
  car.resume_target = resume;
  car.resume_phase = resume_phase;
  return true;
}

// Arrived aside after a make_room out of a deadlock: ask for the old target again.
void ParkingManager::Resume(const std::string& car_id, Car& car) {
  const VertexId target = *car.resume_target;
  const Phase phase = car.resume_phase;
  car.resume_target.reset();
  const std::string why = "resumed after make_room";
  if (OnTheWay(phase)) {
    if (!Send(car_id, car, phase, target, why).ok()) SetPhase(car_id, car, Phase::kIdle, 0);
    return;
  }
  // It was driven by an operator (no mission): its target is asked for it again.
  SetPhase(car_id, car, Phase::kIdle, 0);
  if (Status sent = port_.Dispatch(car_id, target, why); !sent.ok()) {
    Audit(AuditKind::kDispatchFailed, car_id, target, "mission=resume why=" + sent.message());
  } else {
    Audit(AuditKind::kDispatch, car_id, target, "mission=resume reason=" + why);
  }
}

// ---- Targets

bool ParkingManager::Targeted(VertexId vertex) const {
  return std::any_of(cars_.begin(), cars_.end(), [&](const auto& entry) {
    return OnTheWay(entry.second.phase) && entry.second.target == vertex;
  });
}

std::optional<VertexId> ParkingManager::FreeTarget(Role role, VertexId from,
                                                   const LotView& view,
                                                   const std::set<VertexId>& avoid) const {
  std::optional<VertexId> best;
  double best_distance = std::numeric_limits<double>::infinity();
  for (VertexId v : lot_.WithRole(role)) {
    if (view.held.count(v) != 0 || view.booked.count(v) != 0 || Targeted(v) ||
        avoid.count(v) != 0) {
      continue;
    }
    double d = lot_.Distance(from, v);
    if (!std::isfinite(d)) d = std::numeric_limits<double>::max();
    if (!best || d < best_distance) {  // ties: the lower id (WithRole is sorted)
      best = v;
      best_distance = d;
    }
  }
  return best;
}

}  // namespace valet
