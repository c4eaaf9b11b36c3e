// An in-memory FleetPort for the parking manager's unit tests: it plays the
// ledger and the cars' streams. Dispatch grants at once (the car's grant is
// just its target); Drive() then moves the car there and reports it to the
// manager as the Drive handler would. Everything the manager did is recorded.
#ifndef VALET_TESTS_SERVER_MANAGER_FAKE_FLEET_H_
#define VALET_TESTS_SERVER_MANAGER_FAKE_FLEET_H_

#include <algorithm>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "server/manager/fleet_port.h"
#include "server/manager/parking_manager.h"

namespace valet::manager_testing {

struct Told {
  std::string car_id;
  CarCommand command;
};

struct AuditRow {
  std::string kind;
  std::string car_id;  // "" when none
  VertexId vertex = 0;
  std::string detail;
  ManagerChange state;  // the manager's rows written with it
};

class FakeFleet final : public FleetPort {
 public:
  // ---- The lot, as the tests set it up.
  void Stand(const std::string& car_id, VertexId vertex) {
    CarView& c = view_.cars[car_id];
    c.car_id = car_id;
    c.epoch = 1;
    c.vertex = vertex;
    c.connected = true;
    view_.held.insert(vertex);
  }
  void Hold(VertexId vertex) { view_.held.insert(vertex); }
  // The ledger reports `waiter`'s request for `path` stalled behind `blocker` on `at`.
  void Stall(const std::string& waiter, std::vector<VertexId> path, const std::string& blocker,
             VertexId at) {
    view_.cars.at(waiter).waiting = path;
    view_.booked.insert(path.back());
    view_.stalls.push_back({waiter, std::move(path), blocker, at});
  }
  void Free(VertexId vertex) { view_.held.erase(vertex); }
  CarView& car(const std::string& id) { return view_.cars.at(id); }

  // The car drives its grant to the end: leaves where it stood, arrives.
  void Drive(ParkingManager& manager, const std::string& car_id) {
    CarView& c = view_.cars.at(car_id);
    ASSERT_FALSE(c.ahead.empty()) << car_id << " has no grant to drive";
    const VertexId from = c.vertex;
    const VertexId to = c.ahead.back();
    c.ahead.clear();
    c.vertex = to;
    view_.held.erase(from);
    view_.held.insert(to);
    manager.OnDeparted(car_id, from);
    manager.OnArrived(car_id, to);
  }
  // The car leaves the lot's graph (its user drives it off the pick-up vertex).
  void DriveOff(ParkingManager& manager, const std::string& car_id) {
    const VertexId at = view_.cars.at(car_id).vertex;
    view_.held.erase(at);
    manager.OnDeparted(car_id, at);
  }

  // ---- What the manager did.
  std::vector<std::pair<std::string, VertexId>> dispatched;
  std::vector<std::string> withdrawn;
  std::vector<Told> told;
  std::vector<AuditRow> audit;
  std::vector<std::string> left;
  int stop_new_grants = 0;
  int lot_stopped = 0;
  Status refuse_dispatch;  // non-OK: Dispatch fails with it
  int dispatch_attempts = 0;  // every Dispatch call, refused or not

  std::vector<std::string> Kinds() const {
    std::vector<std::string> out;
    for (const AuditRow& r : audit) out.push_back(r.kind);
    return out;
  }
  // Kinds by name, as tests read best; a name that is no kind fails the
  // test rather than counting nothing.
  long Count(const std::string& kind) const {
    EXPECT_TRUE(ParseAuditKind(kind)) << "'" << kind << "' is no audit kind";
    return std::count_if(audit.begin(), audit.end(),
                         [&](const AuditRow& r) { return r.kind == kind; });
  }
  const AuditRow* Last(const std::string& kind) const {
    EXPECT_TRUE(ParseAuditKind(kind)) << "'" << kind << "' is no audit kind";
    for (auto it = audit.rbegin(); it != audit.rend(); ++it) {
      if (it->kind == kind) return &*it;
    }
    return nullptr;
  }
  bool WasTold(const std::string& car_id, CarCommand command) const {
    return std::any_of(told.begin(), told.end(), [&](const Told& t) {
      return t.car_id == car_id && t.command == command;
    });
  }
  VertexId TargetOf(const std::string& car_id) const {
    for (auto it = dispatched.rbegin(); it != dispatched.rend(); ++it) {
      if (it->first == car_id) return it->second;
    }
    return 0;
  }

  // ---- FleetPort
  LotView View() override { return view_; }
  Status Dispatch(const std::string& car_id, VertexId target, const std::string&) override {
    ++dispatch_attempts;
    if (!refuse_dispatch.ok()) return refuse_dispatch;
    CarView& c = view_.cars.at(car_id);
    c.ahead = {target};
    view_.held.insert(target);
    dispatched.emplace_back(car_id, target);
    return Status::Ok();
  }
  Status Withdraw(const std::string& car_id, const std::string&) override {
    CarView& c = view_.cars.at(car_id);
    if (!c.waiting.empty()) view_.booked.erase(c.waiting.back());
    c.waiting.clear();
    withdrawn.push_back(car_id);
    return Status::Ok();
  }
  bool Tell(const std::string& car_id, CarCommand command, const std::string&) override {
    told.push_back({car_id, command});
    return view_.cars.at(car_id).connected;
  }
  Status Leave(const std::string& car_id, Epoch, const std::string&) override {
    for (VertexId v : std::vector<VertexId>{view_.cars.at(car_id).vertex}) view_.held.erase(v);
    view_.cars.erase(car_id);
    left.push_back(car_id);
    return Status::Ok();
  }
  void Audit(AuditKind kind, const std::optional<std::string>& car_id,
             std::optional<VertexId> vertex, const std::string& detail,
             const ManagerChange& state) override {
    audit.push_back(
        {std::string(AuditKindName(kind)), car_id.value_or(""), vertex.value_or(0), detail, state});
    Apply(state);
  }
  void SaveState(const ManagerChange& state) override {
    ++saves_alone;
    Apply(state);
  }

  // ---- The manager's rows as a database would hold them.
  std::map<std::string, MissionRecord> missions;
  std::map<std::int64_t, PickupRecord> pickups;
  std::int64_t last_pickup_id = 0;
  int saves_alone = 0;  // SaveState calls: changes no audit row took along
  ManagerImage Image() const {
    ManagerImage image;
    for (const auto& [id, m] : missions) image.missions.push_back(m);
    std::sort(image.missions.begin(), image.missions.end(),
              [](const MissionRecord& a, const MissionRecord& b) { return a.since_seq < b.since_seq; });
    for (const auto& [id, p] : pickups) image.pickups.push_back(p);
    image.last_pickup_id = last_pickup_id;
    return image;
  }
  int StopNewGrants(const std::string&) override { return ++stop_new_grants, 0; }
  // A restart: the lot stays, the streams are gone until the cars reconnect.
  void DisconnectAll() {
    for (auto& [id, c] : view_.cars) c.connected = false;
  }
  void Reconnect(const std::string& car_id) { view_.cars.at(car_id).connected = true; }
  void LotStopped() override { ++lot_stopped; }

 private:
  void Apply(const ManagerChange& state) {
    for (const std::string& id : state.erase_missions) missions.erase(id);
    for (MissionRecord m : state.put_missions) {
      m.since_seq = static_cast<AuditSeq>(audit.size());
      missions[m.car_id] = m;
    }
    for (std::int64_t id : state.erase_pickups) pickups.erase(id);
    for (const PickupRecord& p : state.put_pickups) pickups[p.pickup_id] = p;
    if (state.last_pickup_id) last_pickup_id = *state.last_pickup_id;
  }

  LotView view_;
};

}  // namespace valet::manager_testing

#endif  // VALET_TESTS_SERVER_MANAGER_FAKE_FLEET_H_
