// What the parking manager needs from the rest of the server: a view of the
// lot (who holds what, who is driving), and the means to act — dispatch a car,
// tell it something, let it leave, audit a decision, stop new grants. The
// manager decides; the port carries decisions out. The RPC layer implements
// it over the ledger and the Drive streams; unit tests implement it in memory.
#ifndef VALET_SERVER_MANAGER_FLEET_PORT_H_
#define VALET_SERVER_MANAGER_FLEET_PORT_H_

#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "common/status.h"
#include "server/domain/records.h"
#include "server/lot/lot.h"

namespace valet {

// One car the ledger knows and that has not left the lot.
struct CarView {
  std::string car_id;
  Epoch epoch = 0;
  VertexId vertex = 0;             // where it stands, or last arrived
  bool connected = false;          // has an open Drive stream and is not lost
  bool halted = false;             // stands still on its own: obstructed, paused or faulted
  std::vector<VertexId> ahead;     // reserved vertices of its grant not reached yet; empty: at rest
  std::vector<VertexId> waiting;   // the path of its waiting request; empty: none
};

// A waiting request no moving car will unblock (the ledger's stall): its
// chain of blockers ends at `blocker` — a car standing with no plan, an
// operator block or a lost car.
struct StallView {
  std::string car_id;              // the waiter
  std::vector<VertexId> path;      // what it waits for
  std::string blocker;             // a car id, or the operator holder
  VertexId at = 0;                 // the vertex the blocker holds
};

struct LotView {
  std::set<VertexId> held;                 // every vertex someone holds (any kind)
  std::set<VertexId> booked;               // targets of waiting requests and active grants
  std::map<std::string, CarView> cars;     // by car id
  std::vector<StallView> stalls;
  std::vector<std::vector<std::string>> deadlocks;  // wait-for cycles of cars
  const CarView* Find(const std::string& car_id) const {
    auto it = cars.find(car_id);
    return it == cars.end() ? nullptr : &it->second;
  }
};

// What a car can be told on its Drive stream by the manager.
enum class CarCommand { kCharge, kHandOver, kStopAtNextVertex, kShutdown };

class FleetPort {
 public:
  virtual ~FleetPort() = default;

  virtual LotView View() = 0;
  // Plans a path from where the car stands to `target` and reserves it,
  // queueing (FIFO) when it conflicts; the car is told `navigate` once
  // granted. Errors: the car cannot be dispatched (not connected, no path,
  // the lot shut down…); nothing was reserved.
  virtual Status Dispatch(const std::string& car_id, VertexId target, const std::string& reason) = 0;
  // Gives up the car's waiting request, if it has one (a deadlock's way out).
  virtual Status Withdraw(const std::string& car_id, const std::string& reason) = 0;
  // False when the car has no open stream.
  virtual bool Tell(const std::string& car_id, CarCommand command, const std::string& reason) = 0;
  // The car leaves the active fleet (Ledger::Leave): every hold ends.
  virtual Status Leave(const std::string& car_id, Epoch epoch, const std::string& reason) = 0;
  // An audit row (Ledger::Record); also seen live on WatchEvents. `state` is
  // what changed in the manager's durable state with it (its missions, the
  // pick-up queue), written in the same transaction. A row that cannot be
  // written (the database failed) is the port's to log: it does not change
  // the decision already carried out.
  virtual void Audit(AuditKind kind, const std::optional<std::string>& car_id,
                     std::optional<VertexId> vertex, const std::string& detail,
                     const ManagerChange& state) = 0;
  // A change of the durable state that no row of the manager's records (a
  // car that left the lot, one re-adopted where it stands).
  virtual void SaveState(const ManagerChange& state) = 0;
  // No new grants from now on; waiting reservations are withdrawn (their
  // number is returned).
  virtual int StopNewGrants(const std::string& reason) = 0;
  // The ordered shutdown is over; called once, just before every connected
  // car is told `shutdown`, so their streams closing is expected, not a loss.
  // The server process ends after it.
  virtual void LotStopped() = 0;
};

}  // namespace valet

#endif  // VALET_SERVER_MANAGER_FLEET_PORT_H_
