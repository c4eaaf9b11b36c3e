// Serving the pick-up queue (issue 34): which car goes, to which pick-up
// vertex, and which cars drive ahead to wait next to a busy one.
//
// Requests are served in the order they were made: the user who asked first
// is the first one a car is sent for. What the policy chooses is the car (for
// "any car") and the pick-up vertex:
//   kBaseline  a charged car resting at a charger first, then the one parked
//              longest; the pick-up vertex nearest to it in a straight line.
//   kNearest   the (car, free pick-up vertex) pair with the shortest drive
//              around what others hold (PickupRoutes); and while every
//              pick-up vertex is busy, staging.
//
// Staging is safe for the ledger for the reason every mission is: the spot is
// a parking spot nobody holds, no request or grant has booked and no other
// mission heads for (FreeVertex), reserved through the same Dispatch as any
// drive (rules.h R3, and F1-F6 when pipelined). At most one car is staged per
// pick-up vertex, so staging cannot empty the lot's spots onto one corner.
#include <algorithm>
#include <functional>
#include <tuple>

#include "server/manager/parking_manager.h"
#include "server/planner/distances.h"

namespace valet {

bool MayUnblockDecisions(AuditKind kind) {
  switch (kind) {
    case AuditKind::kUnblock:       // an operator reopened a vertex
    case AuditKind::kForceRelease:  // an operator freed a car's holds
    case AuditKind::kLeave:         // a car left the lot: its vertex and target are free
    case AuditKind::kWithdraw:      // a waiting request gave up: its target is not booked
    case AuditKind::kResume:        // the lot or a car resumed after a pause
      return true;
    default:
      return false;
  }
}

bool ParkingManager::FreeVertex(VertexId v, const LotView& view) const {
  return view.held.count(v) == 0 && view.booked.count(v) == 0 && !Targeted(v);
}

bool ParkingManager::ServePickups(const LotView& view) {
  if (lot_.WithRole(Role::kPickup).empty()) return false;
  const bool in_place = ServeInPlace(view);
  return (options_.pickup_policy == PickupPolicy::kBaseline ? ServePickupsInOrder(view)
                                                            : ServePickupsNearest(view)) ||
         in_place;
}

// A ready car standing on a pick-up vertex (an operator left it there) is
// handed over where it stands: sending any other car would wait for the
// vertex it holds, and nothing else would ever move it.
bool ParkingManager::ServeInPlace(const LotView& view) {
  bool served = false;
  const std::deque<PickupRequest> queued = pickups_.requests();
  for (const PickupRequest& request : queued) {
    for (auto& [id, car] : cars_) {
      const Vertex* at = lot_.Find(car.vertex);
      if (at == nullptr || at->role != Role::kPickup) continue;
      if (request.car_id && *request.car_id != id) continue;
      const CarView* seen = view.Find(id);
      if (seen == nullptr || seen->vertex != car.vertex || !seen->waiting.empty() ||
          !Available(id, car, request, view)) {
        continue;
      }
      const std::string car_id = id;  // ArrivedAtTarget may not keep `id` valid
      car.retry.reset();
      SetPhase(car_id, car, Phase::kToPickup, car.vertex);
      car.pickup = request;
      pickups_.Remove(request.id);
      Audit(AuditKind::kDispatch, car_id, car.vertex,
            "mission=to_pickup reason=pick-up request " + std::to_string(request.id) +
                "; it stands on the pick-up vertex");
      ArrivedAtTarget(car_id, car);
      served = true;
      break;
    }
  }
  return served;
}

bool ParkingManager::Available(const std::string& car_id, const Car& car,
                               const PickupRequest& request, const LotView& view) const {
  // A car whose last dispatch failed waits out its backoff: sending it again
  // now would fail again, and "any car" looks for another one meanwhile.
  const CarView* seen = view.Find(car_id);
  if (!car.connected || seen == nullptr || !seen->connected || !seen->ahead.empty() ||
      !MayRetry(car)) {
    return false;
  }
  if (request.car_id) {
    const Phase p = car.phase;
    return Ready(p) || p == Phase::kAwaitingSpace || p == Phase::kIdle;
  }
  return Ready(car.phase) && !pickups_.Names(car_id);  // never a car another user asked for
}

// ---- kBaseline

bool ParkingManager::ServePickupsInOrder(const LotView& view) {
  bool served = false;
  const std::deque<PickupRequest> queued = pickups_.requests();
  for (const PickupRequest& request : queued) {
    std::optional<std::string> chosen;
    if (request.car_id) {
      auto it = cars_.find(*request.car_id);
      if (it != cars_.end() && Available(it->first, it->second, request, view)) chosen = it->first;
    } else {
      std::tuple<int, std::int64_t> best_key{0, 0};
      for (const auto& [id, car] : cars_) {
        if (!Available(id, car, request, view)) continue;
        const std::tuple<int, std::int64_t> key{car.phase == Phase::kCharged ? 0 : 1,
                                                car.ready_since};
        if (!chosen || key < best_key) {
          chosen = id;
          best_key = key;
        }
      }
    }
    if (!chosen) continue;
    Car& car = cars_.at(*chosen);
    const std::optional<VertexId> pickup = FreeTarget(Role::kPickup, car.vertex, view);
    if (!pickup) break;  // every pick-up vertex busy: nobody can be served
    if (Send(*chosen, car, Phase::kToPickup, *pickup,
             "pick-up request " + std::to_string(request.id), &request)
            .ok()) {
      served = true;
    }
  }
  return served;
}

// ---- kNearest

// The car for `request` (the one it names, or any ready one) that reaches
// one of `to` soonest, and that vertex; ties (and unreachable) go to the
// lower car id, then the lower vertex id. `skip` leaves cars out.
std::optional<ParkingManager::Nearest> ParkingManager::NearestFor(
    const PickupRequest& request, const std::vector<VertexId>& to, const LotView& view,
    PickupRoutes& routes, const std::function<bool(const Car&)>& skip) const {
  std::optional<Nearest> best;
  auto consider = [&](const std::string& id, const Car& car) {
    if ((skip && skip(car)) || !Available(id, car, request, view)) return;
    for (VertexId u : to) {
      const double cost = routes.Cost(car.vertex, u);
      if (!best || cost < best->cost) best = Nearest{id, u, cost};
    }
  };
  if (request.car_id) {
    if (auto it = cars_.find(*request.car_id); it != cars_.end()) consider(it->first, it->second);
  } else {
    for (const auto& [id, car] : cars_) consider(id, car);
  }
  return best;
}

bool ParkingManager::ServePickupsNearest(const LotView& view) {
  PickupRoutes routes(lot_, view.held);
  std::vector<VertexId> free;
  for (VertexId v : lot_.WithRole(Role::kPickup)) {
    if (FreeVertex(v, view)) free.push_back(v);
  }
  std::set<PickupId> queued;
  for (const PickupRequest& r : pickups_.requests()) queued.insert(r.id);
  bool served = false;
  auto send = [&](const std::string& id, Car& car, const PickupRequest& request, VertexId to) {
    // Staged for this request, or for another one a car nearer then took.
    const bool staged = car.staged_for.has_value();
    if (!Send(id, car, Phase::kToPickup, to,
              "pick-up request " + std::to_string(request.id) +
                  (staged ? " from its staging spot" : std::string()),
              &request)
             .ok()) {
      return false;
    }
    served = true;
    std::erase(free, to);
    return true;
  };
  // A pick-up vertex that frees goes to the car staged beside it first: it
  // is there in seconds, and its request is among the first few queued (one
  // staged car per pick-up vertex, staged in queue order), so the queue's
  // order bends by at most the number of pick-up vertices.
  for (const VertexId u : std::vector<VertexId>(free)) {
    for (auto& [id, car] : cars_) {
      if (!car.staged_for || car.staged_bay != u || queued.count(*car.staged_for) == 0) continue;
      const auto it = std::find_if(pickups_.requests().begin(), pickups_.requests().end(),
                                   [&](const PickupRequest& r) { return r.id == *car.staged_for; });
      if (it == pickups_.requests().end()) continue;  // served in this pass
      const PickupRequest request = *it;
      if (Available(id, car, request, view) && send(id, car, request, u)) break;
    }
  }
  const std::deque<PickupRequest> waiting = pickups_.requests();
  for (const PickupRequest& request : waiting) {
    if (free.empty()) break;  // every pick-up vertex busy: the rest can only stage
    const std::optional<Nearest> chosen = NearestFor(request, free, view, routes);
    if (chosen) (void)send(chosen->car_id, cars_.at(chosen->car_id), request, chosen->to);
  }
  if (!free.empty() || pickups_.empty() || shutdown_) return served;
  Stage(view, routes);
  return served;
}

// Every pick-up vertex is busy (a hand-over, a car driving onto it, a
// block): the cars of the next requests, in queue order and one per pick-up
// vertex, drive to the free parking spot nearest to a pick-up vertex that
// has no staged car yet — the (car, pick-up vertex) pair with the shortest
// drive — when that spot is nearer than where they stand. A car already
// standing nearer than any free spot waits where it is.
void ParkingManager::Stage(const LotView& view, PickupRoutes& routes) {
  std::set<PickupId> queued;
  for (const PickupRequest& r : pickups_.requests()) queued.insert(r.id);
  std::set<VertexId> open;  // pick-up vertices with no car staged beside them
  for (VertexId u : lot_.WithRole(Role::kPickup)) open.insert(u);
  std::set<PickupId> staged;
  for (const auto& [id, car] : cars_) {
    if (car.staged_for && queued.count(*car.staged_for) != 0) {
      staged.insert(*car.staged_for);
      open.erase(car.staged_bay);
    }
  }
  // A spot a staging drive took in this pass is not free for the next.
  std::set<VertexId> taken;
  for (const PickupRequest& request : pickups_.requests()) {
    if (open.empty()) return;
    if (staged.count(request.id) != 0) continue;
    const std::optional<Nearest> chosen = NearestFor(
        request, std::vector<VertexId>(open.begin(), open.end()), view, routes,
        [&](const Car& car) {  // staged for another request, or not standing ready
          return (car.staged_for && queued.count(*car.staged_for) != 0) || !Ready(car.phase);
        });
    if (!chosen) continue;
    Car& car = cars_.at(chosen->car_id);
    const VertexId bay = chosen->to;
    // The spot must save more than a vertex's width of driving, or the
    // staging drive costs more than it gains.
    const double margin = 2 * lot_.policy().vertex_radius;
    std::optional<VertexId> spot;
    double spot_cost = chosen->cost - margin;
    for (VertexId v : lot_.WithRole(Role::kParking)) {
      if (v == car.vertex || taken.count(v) != 0 || !FreeVertex(v, view)) continue;
      const double cost = routes.Cost(v, bay);
      if (cost < spot_cost) {
        spot = v;
        spot_cost = cost;
      }
    }
    open.erase(bay);
    // It stands as near as any free spot: it waits where it is, and is
    // looked at again next time (a nearer spot may free).
    if (!spot) continue;
    const std::string why = "stage for pick-up request " + std::to_string(request.id) +
                            " next to pick-up vertex " + std::to_string(bay) +
                            " (every pick-up vertex is busy)";
    if (Send(chosen->car_id, car, Phase::kToParking, *spot, why).ok()) {
      car.staged_for = request.id;
      car.staged_bay = bay;
      taken.insert(*spot);
    }
  }
}

// ---- The periodic check

bool ParkingManager::SomethingWaits() const {
  if (!pickups_.empty()) return true;
  return std::any_of(cars_.begin(), cars_.end(), [](const auto& entry) {
    return entry.second.phase == Phase::kAwaitingSpace;
  });
}

void ParkingManager::Sweep() {
  last_sweep_ = clock_();
  sweeping_ = true;
  Reconcile();
  sweeping_ = false;
}

}  // namespace valet
