// The parking manager: the paper's user story (docs/design.md) as mission policy.
// It turns what cars report and what operators ask into missions — drop-off
// → charging or parking, charged → parking or pick-up, pick-up requests
// served FIFO, hand-over and leaving — and runs the lot's ordered shutdown
// (operator's, or an obstruction that outlasts the lot's timeout).
//
// A plain single-threaded class: it owns its state and is driven by events,
// one at a time (ManagerLoop gives it a thread of its own in the server; unit
// tests call it directly). Time comes from the injected clock, so timeouts are
// tested without sleeping. It acts only through the FleetPort, and audits
// every decision there.
//
// A target vertex is "free" when nobody holds it (ledger), no request or
// grant has booked it (the ledger's target booking) and no other mission is
// heading for it.
//
// Stalls and deadlocks (the ledger reports them) are resolved where they can
// be: a car parked or resting (charged) in the way of a stalled request, or
// one car of a ring of standing cars waiting for each other (a swap) whose
// request the server made (a mission or an operator's SendCar), is first
// moved aside to the nearest free parking spot off the blocked paths
// (`make_room`); a car of a ring then asks again for its own target.
#ifndef VALET_SERVER_MANAGER_PARKING_MANAGER_H_
#define VALET_SERVER_MANAGER_PARKING_MANAGER_H_

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "common/status.h"
#include "server/lot/lot.h"
#include "server/manager/car_phase.h"
#include "server/manager/fleet_port.h"
#include "server/manager/pickup_queue.h"
#include "server/manager/pickup_routes.h"

namespace valet {

using ManagerClock = std::function<std::int64_t()>;  // ms, monotonic

// How the manager serves a queue of pick-ups (docs/operating.md, "How the
// manager chooses").
enum class PickupPolicy {
  // The manager before issue 34, kept for valet-bench lotday to compare
  // with: for "any car", a charged car resting at a charger first, then the
  // one parked longest; nothing moves before a pick-up vertex is free.
  kBaseline,
  // The ready car that reaches a free pick-up vertex soonest (on the
  // planner's path around the vertices others hold); while every pick-up
  // vertex is busy, the cars of the next requests drive to staging spots
  // next to them, so hand-overs follow each other back to back.
  kNearest,
};

struct ManagerOptions {
  // true: a car that enters the lot on a drop-off vertex, or completes a
  // drive there, is dropped off at once. false: only Admin.DropOff does it.
  bool auto_dropoff = false;
  // How long the ordered shutdown waits for cars in motion to come to rest.
  std::int64_t shutdown_deadline_ms = 30000;
  // A failed automatic dispatch is retried after a backoff that doubles from
  // the first to the last figure (or sooner, when the car reconnects or a
  // spot frees), so a car that cannot be sent costs a bounded number of
  // attempts and one dispatch_failed row per cause.
  std::int64_t retry_min_ms = 1000;
  std::int64_t retry_max_ms = 60000;
  PickupPolicy pickup_policy = PickupPolicy::kNearest;
  // The safety net under the events (OnLotChanged and the car reports):
  // while a pick-up is queued or a car awaits space, the manager looks
  // again at least this often, for whatever no event announced. 0: never
  // (the randomized test that proves the events alone suffice).
  std::int64_t sweep_ms = 5000;
};

struct DropOffOutcome {
  Phase phase = Phase::kAwaitingSpace;  // kToCharging, kToParking or kAwaitingSpace
  VertexId target = 0;                  // 0 while awaiting space
};

struct PickupOutcome {
  PickupId pickup_id = 0;
  std::optional<std::string> car_id;  // the car sent; nullopt while queued
  VertexId pickup_vertex = 0;         // where it is sent; 0 while queued
  int position = 0;                   // in the queue (1 = next); 0 when served at once
};

struct ShutdownOutcome {
  int cars_connected = 0;             // every one is told `shutdown` once all are at rest
  std::vector<std::string> stopping;  // in motion: told to stop at their next vertex
  int requests_withdrawn = 0;         // waiting reservations given up
  std::int64_t deadline_ms = 0;       // on the manager's clock
};

class ParkingManager {
 public:
  // `lot` and `port` must outlive the manager.
  ParkingManager(const Lot& lot, FleetPort& port, ManagerClock clock, ManagerOptions options = {});

  // At start, before any event: the missions and the pick-up queue as the
  // database held them (issue 16). Each car's mission goes on when it
  // reconnects; a car that has left the lot loses its row. Audited once
  // (manager_resumed) when there was anything to resume.
  void Resume(const ManagerImage& image);

  // ---- Car reports (after the ledger has applied them).
  // A car opened a session standing on `vertex` (resumed: it was known).
  void OnEntered(const std::string& car_id, Epoch epoch, VertexId vertex, double battery,
                 bool resumed);
  void OnArrived(const std::string& car_id, VertexId vertex);
  void OnDeparted(const std::string& car_id, VertexId vertex);
  void OnBattery(const std::string& car_id, double battery);
  // An obstruction started (cleared = false) or ended.
  void OnObstruction(const std::string& car_id, VertexId vertex, bool cleared);
  // The car answered stop_at_next_vertex.
  void OnStopping(const std::string& car_id, VertexId vertex);
  // Its stream closed or it missed its heartbeat.
  void OnSessionEnded(const std::string& car_id, Epoch epoch, const std::string& why);
  // The ledger reported a new stall or deadlock: move a blocker aside if a
  // spot is free (make_room); otherwise audit once that the operator must act.
  void OnStall();
  // The ledger resynced the car on `vertex` after OFF_PATH (rules.h, C4,
  // C5): it stands there with no grant, so its mission, if any, ends (a
  // pick-up it served is queued again) and its place is taken as found.
  void OnResynced(const std::string& car_id, VertexId vertex, const std::string& why);
  // An operator sent the car somewhere (Admin.SendCar): its mission, if any, ends.
  void OnOperatorDispatch(const std::string& car_id, VertexId target);
  // The ledger committed a change that can make a waiting decision succeed
  // and that no car report carries (MayUnblockDecisions: an unblock, a
  // force-release, a car leaving the lot, a withdrawn request, a resume):
  // queued pick-ups, cars awaiting space and failed dispatches are looked
  // at again at once.
  void OnLotChanged();

  // ---- Operator requests.
  // The car stands on a drop-off vertex: decide where it goes.
  // NOT_FOUND unknown car; FAILED_PRECONDITION not connected, not on a
  // drop-off vertex, driving, already on a mission, or the lot shutting down.
  Result<DropOffOutcome> DropOff(const std::string& car_id);
  // A user wants `car_id` (or any ready car) at pick-up. Served at once when
  // a car and a pick-up vertex are free; otherwise queued FIFO.
  // NOT_FOUND unknown car; FAILED_PRECONDITION the car is already going to
  // or at pick-up, already requested, lost, or the lot shutting down.
  Result<PickupOutcome> RequestPickup(const std::optional<std::string>& car_id);
  // Ordered shutdown: no new grants, cars in motion stop at their next
  // vertex, then every car is told to shut down. FAILED_PRECONDITION when it
  // has already begun.
  Result<ShutdownOutcome> Shutdown(const std::string& reason);

  // The server drains (SIGINT/SIGTERM): from now on the manager acts on
  // nothing — no dispatch, no command, no audit row — and refuses requests
  // with UNAVAILABLE, so what is still queued for it is handled at once and
  // the process can end. The restarted server resumes from the ledger, as
  // after a crash.
  void BeginDrain();
  bool draining() const { return draining_; }

  // Checks the clock: obstruction timeout, shutdown deadline, retries due.
  void Tick();
  // When Tick next has something to check; nullopt: nothing is timed.
  std::optional<std::int64_t> NextDeadline() const;

  bool shutting_down() const { return shutdown_.has_value(); }
  bool stopped() const { return stopped_; }
  // For queries and tests: the phase of a car the manager knows.
  std::optional<Phase> PhaseOf(const std::string& car_id) const;
  std::optional<VertexId> TargetOf(const std::string& car_id) const;
  const PickupQueue& pickups() const { return pickups_; }
  // Dispatches the periodic check made that no event had made: each one is
  // an event the list in OnLotChanged (or a car report) missed.
  std::uint64_t sweep_dispatches() const { return sweep_dispatches_; }

 private:
  struct Car {
    Phase phase = Phase::kIdle;
    Epoch epoch = 0;
    VertexId vertex = 0;           // where it stands or last arrived
    VertexId target = 0;           // mission target (OnTheWay, kHandedOver: the pick-up vertex)
    std::int64_t since = 0;        // when it entered its phase
    double battery = -1;           // -1 never reported
    bool connected = true;
    std::int64_t ready_since = 0;  // when it became ready (parked/charged)
    std::optional<PickupRequest> pickup;  // the request it serves (kToPickup, kHandedOver)
    std::optional<std::int64_t> obstructed_since;
    VertexId obstructed_at = 0;
    // Set by a failed automatic dispatch, cleared by a successful one.
    struct Retry {
      std::string cause;                     // mission, code, message: audited once
      int failures = 0;                      // in a row; sets the backoff
      std::optional<std::int64_t> not_before;  // nullopt: at the next chance
    };
    std::optional<Retry> retry;
    bool restored = false;  // from the database, and not reconnected since
    // Moved aside out of a deadlock: where it was going, asked again on arrival.
    std::optional<VertexId> resume_target;
    Phase resume_phase = Phase::kIdle;
    VertexId operator_target = 0;  // the last Admin.SendCar target; 0 none
    // Sent to (or standing at) a staging spot for this queued pick-up
    // (PickupPolicy::kNearest). Not saved: after a restart the car is a
    // parked car next to the pick-up vertex, which the nearest rule picks
    // first anyway.
    std::optional<PickupId> staged_for;
    VertexId staged_bay = 0;  // the pick-up vertex it is staged beside
  };
  // Saves, when the outermost public call returns, what it changed in the
  // durable state that no audit row took along (parking_manager_durable.cc).
  class SaveOnReturn {
   public:
    explicit SaveOnReturn(ParkingManager& m) : m_(m) { ++m_.calls_; }
    ~SaveOnReturn() {
      if (--m_.calls_ == 0) m_.SaveState();
    }
    SaveOnReturn(const SaveOnReturn&) = delete;
    SaveOnReturn& operator=(const SaveOnReturn&) = delete;

   private:
    ParkingManager& m_;
  };
  struct ShutdownState {
    std::string reason;
    std::int64_t deadline = 0;
  };

  Car& Track(const std::string& car_id);
  void SetPhase(const std::string& car_id, Car& car, Phase phase, VertexId target);

  // Decisions.
  Result<DropOffOutcome> Decide(const std::string& car_id, Car& car, const LotView& view);
  // `serving`: the pick-up request the mission serves; it leaves the queue
  // with the dispatch row.
  Status Send(const std::string& car_id, Car& car, Phase phase, VertexId target,
              const std::string& why, const PickupRequest* serving = nullptr);
  void DispatchFailed(const std::string& car_id, Car& car, Phase phase, VertexId target,
                      const Status& why);
  // False while the car's last automatic dispatch failed and its backoff runs.
  bool MayRetry(const Car& car) const;
  // Something a failed dispatch may have waited for changed (a spot freed):
  // every car in backoff may try again at the next chance.
  void RetrySoon();
  void RetryDue();
  static Status DrainingRefusal();

  // Durable state (parking_manager_durable.cc).
  std::optional<MissionRecord> DurableMission(const std::string& car_id, const Car& car) const;
  // What changed since the last save; the saved image is updated with it.
  ManagerChange TakeStateChange();
  void SaveState();
  // A car restored from the database reconnected: its mission goes on.
  void ContinueMission(const std::string& car_id, Car& car);
  void Adopt(const std::string& car_id, Car& car, VertexId vertex, const LotView& view);
  void ArrivedAtTarget(const std::string& car_id, Car& car);
  void StartCharging(const std::string& car_id, Car& car);
  void Charged(const std::string& car_id, Car& car);
  void DrivenAway(const std::string& car_id, Car& car, const std::string& how);
  // Serves what waits (pick-ups, cars at drop-off) now that something changed.
  void Reconcile();
  bool ServePickups(const LotView& view);
  void ServeAwaitingSpace(const LotView& view);
  // The pick-up policies (parking_manager_pickups.cc).
  bool ServeInPlace(const LotView& view);
  bool ServePickupsInOrder(const LotView& view);  // PickupPolicy::kBaseline
  bool ServePickupsNearest(const LotView& view);  // PickupPolicy::kNearest
  // While every pick-up vertex is busy: the cars of the next requests drive
  // to free parking spots next to them.
  void Stage(const LotView& view, PickupRoutes& routes);
  struct Nearest {
    std::string car_id;
    VertexId to = 0;
    double cost = 0;
  };
  std::optional<Nearest> NearestFor(const PickupRequest& request, const std::vector<VertexId>& to,
                                    const LotView& view, PickupRoutes& routes,
                                    const std::function<bool(const Car&)>& skip = {}) const;
  // Standing and free to be sent for `request`.
  bool Available(const std::string& car_id, const Car& car, const PickupRequest& request,
                 const LotView& view) const;
  // A vertex of `role` nobody holds, booked or heads for.
  bool FreeVertex(VertexId v, const LotView& view) const;
  // The periodic safety net (ManagerOptions::sweep_ms).
  bool SomethingWaits() const;
  void Sweep();

  // Stalls and deadlocks.
  void ResolveBlockages(const LotView& view);
  void RecheckStallsBehind(const std::string& car_id);
  bool MakeRoom(const std::string& car_id, Car& car, const std::set<VertexId>& keep_clear,
                const std::string& why, bool withdraw, const LotView& view);
  void Resume(const std::string& car_id, Car& car);

  // Targets.
  std::optional<VertexId> FreeTarget(Role role, VertexId from, const LotView& view,
                                     const std::set<VertexId>& avoid = {}) const;
  bool Targeted(VertexId vertex) const;
  std::optional<std::string> ReadyCarFor(const PickupRequest& request, const LotView& view) const;

  // Ordered shutdown (parking_manager_shutdown.cc).
  void BeginShutdown(const std::string& cause, const std::string& reason,
                     ShutdownOutcome* outcome);
  void CheckObstructions();
  void CheckShutdown();
  void FinishShutdown(const LotView& view, const std::vector<std::string>& not_at_rest);

  void Audit(AuditKind kind, const std::optional<std::string>& car_id,
             std::optional<VertexId> vertex, const std::string& detail);

  const Lot& lot_;
  FleetPort& port_;
  ManagerClock clock_;
  ManagerOptions options_;
  std::map<std::string, Car> cars_;  // by car id; cars that left are forgotten
  PickupQueue pickups_;
  std::optional<ShutdownState> shutdown_;
  std::set<std::string> unresolved_;  // blockages audited as make_room_failed, until they end
  // Stalled behind, but not connected when the stall was looked at (RecheckStallsBehind).
  std::set<std::string> offline_blockers_;
  bool stopped_ = false;
  bool draining_ = false;
  // The durable state as last handed to the port.
  std::map<std::string, MissionRecord> saved_missions_;
  std::map<PickupId, PickupRecord> saved_pickups_;
  PickupId saved_last_pickup_ = 0;
  int calls_ = 0;  // public calls under way (SaveOnReturn)
  // The periodic check (Sweep): when it last looked, whether it runs now.
  std::int64_t last_sweep_ = 0;
  bool sweeping_ = false;
  std::uint64_t sweep_dispatches_ = 0;
};

// Whether a committed ledger row of this kind can make a decision the
// manager is waiting on succeed without any car report saying so: the
// rows the RPC layer turns into OnLotChanged.
bool MayUnblockDecisions(AuditKind kind);

}  // namespace valet

#endif  // VALET_SERVER_MANAGER_PARKING_MANAGER_H_
