// One parking day in simulated time over the REAL ledger (SQLite) and the
// REAL ParkingManager, joined by an in-process FleetPort: model users and
// cars, continuous time in ms, an event queue. Single-threaded apart from
// the ledger's writer thread (its listener only sets flags and counts).
//
// A car stands at a vertex's centre. Granted a path, it drives edge by edge
// at `speed`: it leaves the radius of the vertex behind after radius/speed
// (Ledger::Release, OnDeparted), enters the next vertex's radius at
// (length - radius)/speed (Ledger::Arrive, OnArrived) and reaches its centre
// at length/speed, where it goes on if the next vertex is already its own.
//
// Drop-off: a user drives up to the entrance; if every drop-off vertex is
// taken (by a user still dwelling or a car not yet gone), they wait in the
// entrance queue (FIFO). On a drop-off vertex the user dwells 30-90 s, then
// the car enters the lot there (Ledger::Attach, OnEntered) and the model
// calls ParkingManager::DropOff (auto_dropoff stays off). Its drop-off wait
// ends when the car leaves the drop-off vertex's radius.
//
// Pick-up: RequestPickup at the script's time; the manager's kHandover row
// (detail "pickup=N") ends the wait. The user dwells 30-90 s, drives off,
// and once the car has left the pick-up vertex's radius the model reports
// OnDeparted there; the manager lets the car leave the lot (Ledger::Leave).
#ifndef VALET_BENCH_LOTDAY_DAY_SIM_H_
#define VALET_BENCH_LOTDAY_DAY_SIM_H_

#include <atomic>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <queue>
#include <string>
#include <vector>

#include "bench/lotday/demand.h"
#include "server/ledger/ledger.h"
#include "server/manager/fleet_port.h"
#include "server/manager/parking_manager.h"

namespace valet::bench::lotday {

struct SimParams {
  double speed = 2.0;             // sim units per second
  double charge_per_hour = 0.5;   // battery fraction per hour on a charger
  double dwell_min_s = 30;        // users at drop-off and at pick-up
  double dwell_max_s = 90;
  double drain_limit_h = 6.0;     // after the script's last event, at most this long to drain
  PickupPolicy policy = PickupPolicy::kBaseline;
  std::uint64_t seed = 1;         // dwells and the rush's parking spots
};

struct PickupSample {
  double requested_s = 0;     // simulated time of RequestPickup
  double wait_s = 0;          // until the kHandover row
  double unloaded_s = 0;      // the car's shortest path to the pick-up vertex / speed, lot empty
  double battery = 0;         // at hand-over
  bool was_charging = false;  // the car handed over was on a charger, charging, when asked for
};

struct DayResult {
  std::vector<double> dropoff_waits_s;
  std::vector<PickupSample> pickups;   // handed over, in hand-over order
  int pickups_requested = 0;
  int pickups_as_any = 0;              // "any", by the script or because the car had gone
  int entrance_queue_max = 0;
  std::uint64_t missions_done = 0;     // mission_done rows
  std::uint64_t make_room = 0;         // make_room rows
  std::uint64_t deadlocks = 0;         // the ledger's on_deadlock
  std::uint64_t stalls = 0;            // the ledger's on_stall
  double charging_s = 0;               // summed over cars actually charging
  int chargers = 0;
  int pickup_vertices = 0;
  int cars_left_in_lot = 0;            // at the end (drained: 0)
  double end_s = 0;                    // simulated time at the end
  double wall_s = 0;
  int errors = 0;                      // model calls the ledger or the manager refused
  std::string first_error;
};

class DaySim final : public FleetPort {
 public:
  DaySim(const Lot& lot, const Demand& demand, const SimParams& params, const std::string& db_path);
  ~DaySim() override;
  DaySim(const DaySim&) = delete;
  DaySim& operator=(const DaySim&) = delete;

  // Plays the script and drains: runs until every pick-up asked for was
  // handed over and the lot is empty, or drain_limit_h past the last event.
  DayResult Run();

  // ---- FleetPort
  LotView View() override;
  Status Dispatch(const std::string& car_id, VertexId target, const std::string& reason) override;
  Status Withdraw(const std::string& car_id, const std::string& reason) override;
  bool Tell(const std::string& car_id, CarCommand command, const std::string& reason) override;
  Status Leave(const std::string& car_id, Epoch epoch, const std::string& reason) override;
  void Audit(AuditKind kind, const std::optional<std::string>& car_id, std::optional<VertexId> vertex,
             const std::string& detail, const ManagerChange& state) override;
  void SaveState(const ManagerChange& state) override;
  int StopNewGrants(const std::string& reason) override;
  void LotStopped() override {}

 private:
  enum class Ev { kUserArrives, kEnter, kAskPickup, kDepart, kArrive, kCentre, kBattery, kDriveOff };
  struct Event {
    std::int64_t at_ms = 0;
    std::uint64_t seq = 0;
    Ev kind = Ev::kUserArrives;
    std::string car;
    VertexId vertex = 0;
    bool any = false;
    bool operator>(const Event& o) const { return at_ms != o.at_ms ? at_ms > o.at_ms : seq > o.seq; }
  };
  struct Car {
    Epoch epoch = 0;
    VertexId at = 0;             // the vertex it stands on or last arrived at
    bool in_lot = false;
    bool gone = false;           // left the lot
    bool moving = false;
    double battery = 1.0;
    bool charging = false;
    std::int64_t charging_since = 0;
    bool handed_over = false;
    int bay = -1;                // the drop-off vertex's index while it stands there
    std::int64_t arrived_ms = 0; // its user at the entrance
  };
  struct Request {
    std::int64_t at_ms = 0;
    std::map<std::string, VertexId> where;  // every car's vertex at the time
    std::map<std::string, bool> charging;   // and whether it was charging
  };

  void Schedule(std::int64_t at_ms, Ev kind, const std::string& car, VertexId vertex = 0, bool any = false);
  void Handle(const Event& e);
  void UserArrives(const std::string& car_id);
  void TakeBay(const std::string& car_id, int bay);
  void Enter(const std::string& car_id, VertexId vertex);
  void AskPickup(const std::string& car_id, bool any);
  void Depart(const std::string& car_id, VertexId vertex);
  void Arrive(const std::string& car_id, VertexId vertex);
  void DriveOff(const std::string& car_id, VertexId vertex);
  void StopCharging(Car& car);
  // Cars standing at a centre whose grant's next vertex is theirs start driving.
  void Kick();
  void Deliver();
  bool Drained() const;
  double DwellS(const std::string& car_id, int what) const;
  double UnloadedS(VertexId from, VertexId to);
  void Error(const std::string& what);
  double RadiusS() const;

  const Lot& lot_;
  const Demand& demand_;
  SimParams params_;
  std::unique_ptr<Ledger> ledger_;
  std::unique_ptr<ParkingManager> manager_;
  std::atomic<std::int64_t> now_ms_{0};  // read by the ledger's writer (its clock)
  std::uint64_t seq_ = 0;
  std::priority_queue<Event, std::vector<Event>, std::greater<>> events_;
  std::map<std::string, Car> cars_;
  std::vector<VertexId> dropoffs_;
  std::vector<std::string> bays_;  // by drop-off index: the user or car on it; empty: free
  std::deque<std::string> entrance_;
  std::map<PickupId, Request> requests_;
  std::map<std::pair<VertexId, VertexId>, double> unloaded_;
  std::size_t script_events_left_ = 0;
  int drive_offs_pending_ = 0;
  DayResult result_;

  // Set and counted by the ledger's writer thread (its listener).
  std::atomic<bool> moved_{true};            // a grant, hand-off or any row: look at the cars
  std::atomic<bool> blockage_pending_{false};
  std::atomic<bool> lot_change_pending_{false};
  std::atomic<std::uint64_t> deadlocks_{0};
  std::atomic<std::uint64_t> stalls_{0};
};

}  // namespace valet::bench::lotday

#endif  // VALET_BENCH_LOTDAY_DAY_SIM_H_
