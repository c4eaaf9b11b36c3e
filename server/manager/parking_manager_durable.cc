// The manager's durable state (issue 16): what a restart must not forget —
// the mission of every car on one or waiting for one, and the pick-up queue
// in order. The manager keeps its working state in memory; after every
// change it hands the port the difference from what was last saved, with
// the audit row that records the change (Audit), or alone when no row of its
// own does (SaveOnReturn, at the end of the event). Parked, charging and
// charged cars are not saved: where they stand says it, and Adopt re-derives
// them when they reconnect.
#include "server/manager/parking_manager.h"

namespace valet {

namespace {

bool SameMission(const MissionRecord& a, const MissionRecord& b) {
  return a.phase == b.phase && a.target == b.target && a.pickup_id == b.pickup_id &&
         a.pickup_car == b.pickup_car;
}

bool Durable(Phase p) {
  return p == Phase::kAwaitingSpace || OnTheWay(p) || p == Phase::kHandedOver;
}

}  // namespace

std::optional<MissionRecord> ParkingManager::DurableMission(const std::string& car_id,
                                                            const Car& car) const {
  if (!Durable(car.phase)) return std::nullopt;
  MissionRecord m;
  m.car_id = car_id;
  m.phase = std::string(PhaseName(car.phase));
  if (car.target != 0) m.target = car.target;
  if (car.pickup) {
    m.pickup_id = car.pickup->id;
    m.pickup_car = car.pickup->car_id;
  }
  return m;
}

ManagerChange ParkingManager::TakeStateChange() {
  ManagerChange change;
  if (draining_) return change;  // the process is ending; a restart resumes the saved state
  std::map<std::string, MissionRecord> missions;
  for (const auto& [id, car] : cars_) {
    if (auto m = DurableMission(id, car)) missions.emplace(id, std::move(*m));
  }
  for (const auto& [id, m] : missions) {
    auto saved = saved_missions_.find(id);
    if (saved == saved_missions_.end() || !SameMission(saved->second, m)) {
      change.put_missions.push_back(m);
    }
  }
  for (const auto& [id, m] : saved_missions_) {
    if (missions.count(id) == 0) change.erase_missions.push_back(id);
  }
  std::map<PickupId, PickupRecord> pickups;
  for (const PickupRequest& r : pickups_.requests()) {
    pickups.emplace(r.id, PickupRecord{r.id, r.car_id});
  }
  for (const auto& [id, p] : pickups) {
    auto saved = saved_pickups_.find(id);
    if (saved == saved_pickups_.end() || saved->second != p) change.put_pickups.push_back(p);
  }
  for (const auto& [id, p] : saved_pickups_) {
    if (pickups.count(id) == 0) change.erase_pickups.push_back(id);
  }
  if (pickups_.last_id() != saved_last_pickup_) change.last_pickup_id = pickups_.last_id();
  saved_missions_ = std::move(missions);
  saved_pickups_ = std::move(pickups);
  saved_last_pickup_ = pickups_.last_id();
  return change;
}

void ParkingManager::SaveState() {
  ManagerChange change = TakeStateChange();
  if (!change.empty()) port_.SaveState(change);
}

void ParkingManager::Resume(const ManagerImage& image) {
  const SaveOnReturn save(*this);
  const LotView view = port_.View();
  const std::int64_t now = clock_();
  // Waiting order survives: restored cars waited before anyone new.
  std::int64_t order = -static_cast<std::int64_t>(image.missions.size());
  int resumed = 0;
  int dropped = 0;
  for (const MissionRecord& m : image.missions) {
    saved_missions_[m.car_id] = m;
    ++order;
    const std::optional<Phase> phase = ParsePhase(m.phase);
    const CarView* seen = view.Find(m.car_id);
    if (!phase || !Durable(*phase) || seen == nullptr) {  // it left the lot meanwhile
      ++dropped;
      continue;
    }
    Car& car = Track(m.car_id);
    car.phase = *phase;
    car.target = m.target.value_or(0);
    car.since = now + order;
    car.epoch = seen->epoch;
    car.vertex = seen->vertex;
    car.connected = false;  // until it reopens Fleet.Drive
    car.restored = true;
    if (m.pickup_id) car.pickup = PickupRequest{*m.pickup_id, m.pickup_car, now};
    ++resumed;
  }
  std::deque<PickupRequest> queue;
  for (const PickupRecord& p : image.pickups) {
    saved_pickups_[p.pickup_id] = p;
    queue.push_back(PickupRequest{p.pickup_id, p.car_id, now});
  }
  saved_last_pickup_ = image.last_pickup_id;
  pickups_.Restore(std::move(queue), image.last_pickup_id);
  if (image.missions.empty() && image.pickups.empty()) return;
  Audit(AuditKind::kManagerResumed, std::nullopt, std::nullopt,
        "missions=" + std::to_string(resumed) + " pickups=" + std::to_string(image.pickups.size()) +
            " dropped=" + std::to_string(dropped));
}

// Its grant may have ended while the server was down: it stands on its
// target (it arrived), or the grant is gone (a reservation still waiting is
// withdrawn at restart) and it is sent again — or, if that fails, it is
// taken off the mission and its pick-up request goes back in the queue.
void ParkingManager::ContinueMission(const std::string& car_id, Car& car) {
  car.restored = false;
  if (car.phase == Phase::kHandedOver) {
    port_.Tell(car_id, CarCommand::kHandOver,
               "pick-up request " + std::to_string(car.pickup ? car.pickup->id : 0) +
                   ": the user takes over");
    return;
  }
  if (!OnTheWay(car.phase)) return;
  const LotView view = port_.View();
  const CarView* seen = view.Find(car_id);
  if (seen == nullptr || !seen->ahead.empty()) return;  // still driving its grant
  if (car.vertex == car.target) return ArrivedAtTarget(car_id, car);
  const Phase phase = car.phase;
  const VertexId target = car.target;
  const std::optional<PickupRequest> request = car.pickup;
  if (Send(car_id, car, phase, target, "resumed after a restart",
           request ? &*request : nullptr)
          .ok()) {
    return;
  }
  if (request && phase == Phase::kToPickup) pickups_.Requeue(*request);
  SetPhase(car_id, car, Phase::kIdle, 0);
  Adopt(car_id, car, car.vertex, view);
}

}  // namespace valet
