#include "server/rpc/manager_port.h"

#include <spdlog/spdlog.h>

#include <map>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "server/rpc/car_planning.h"
#include "server/rpc/dispatch.h"

namespace valet::rpc {

// One pass over each of the snapshot's lists, grouped by car, then one
// lookup per car: the manager asks for the view on most of its events, and
// when it went through every list for every car, a thousand cars attaching
// at once took seconds of the manager's thread (perf: 29 % of the server's
// CPU in the connection storm of valet-bench swarm).
LotView ManagerPort::View() {
  const LedgerSnapshot snap = core_.ledger().Snapshot();
  LotView view;
  std::map<VertexId, const HoldRecord*> holds;
  std::unordered_map<std::string_view, std::vector<const HoldRecord*>> holds_of;
  for (const HoldRecord& h : snap.holds) {
    view.held.insert(h.vertex_id);
    holds[h.vertex_id] = &h;
    holds_of[h.holder].push_back(&h);
  }
  std::unordered_map<std::string_view, std::vector<const GrantRecord*>> grants_of;
  for (const GrantRecord& g : snap.active_grants) {
    view.booked.insert(g.path.back());
    grants_of[g.car_id].push_back(&g);
  }
  std::unordered_map<std::string_view, const RequestRecord*> waiting_of;
  for (const RequestRecord& r : snap.waiting) {
    view.booked.insert(r.path.back());
    waiting_of[r.car_id] = &r;  // the last one, should a car have two
  }
  for (const Stall& s : snap.stalls) {
    view.stalls.push_back(StallView{s.car_id, s.path, s.blocker, s.at});
  }
  view.deadlocks = snap.deadlocks;
  for (const CarRecord& c : snap.cars) {
    if (!c.active) continue;
    CarView car;
    car.car_id = c.car_id;
    car.epoch = c.epoch;
    const auto session = core_.sessions().FindCar(c.car_id);
    const VertexId hint = session ? session->vertex : 0;
    const HoldRecord* standing = nullptr;  // as StandingVertex picks it
    if (auto own = holds_of.find(c.car_id); own != holds_of.end()) {
      for (const HoldRecord* h : own->second) {
        if (StandsOnRather(*h, standing, hint)) standing = h;
      }
    }
    car.vertex = standing != nullptr ? standing->vertex_id : hint;
    car.connected = !c.lost && session && session->sink && !session->lost;
    car.halted = session && (session->obstructed || session->paused || session->faulted);
    if (auto own = grants_of.find(c.car_id); own != grants_of.end()) {
      for (const GrantRecord* g : own->second) {
        for (VertexId v : g->path) {
          auto h = holds.find(v);
          if (h != holds.end() && h->second->holder == c.car_id &&
              h->second->kind == HoldKind::kReserved) {
            car.ahead.push_back(v);
          }
        }
      }
    }
    if (auto own = waiting_of.find(c.car_id); own != waiting_of.end()) {
      car.waiting = own->second->path;
    }
    view.cars[c.car_id] = std::move(car);
  }
  return view;
}

Status ManagerPort::Dispatch(const std::string& car_id, VertexId target,
                             const std::string& reason) {
  auto outcome = DispatchCar(core_, car_id, target, "parking manager: " + reason);
  return outcome.ok() ? Status::Ok() : outcome.status();
}

Status ManagerPort::Withdraw(const std::string& car_id, const std::string& reason) {
  const LedgerSnapshot snap = core_.ledger().Snapshot();
  for (const RequestRecord& r : snap.waiting) {
    if (r.car_id != car_id) continue;
    for (const CarRecord& c : snap.cars) {
      if (c.car_id != car_id) continue;
      core_.board().Forget(r.request_id);
      return core_.ledger().Withdraw(car_id, c.epoch, r.request_id, reason);
    }
  }
  return Status::Ok();
}

bool ManagerPort::Tell(const std::string& car_id, CarCommand command, const std::string& reason) {
  v1::ServerCommand cmd;
  switch (command) {
    case CarCommand::kCharge:
      cmd.mutable_charge()->set_reason(reason);
      break;
    case CarCommand::kHandOver:
      // Before the command goes out: the car's stream closing after it is
      // its user driving away, not a lost car.
      core_.sessions().Update(car_id, [](CarSession& s) { s.handed_over = true; });
      cmd.mutable_hand_over()->set_reason(reason);
      break;
    case CarCommand::kStopAtNextVertex:
      cmd.mutable_stop_at_next_vertex()->set_reason(reason);
      break;
    case CarCommand::kShutdown:
      cmd.mutable_shutdown()->set_reason(reason);
      break;
  }
  const bool told = core_.sessions().Push(car_id, cmd);
  if (!told) spdlog::warn("event=command_undelivered car={} why=\"not connected\"", car_id);
  return told;
}

Status ManagerPort::Leave(const std::string& car_id, Epoch epoch, const std::string& reason) {
  return core_.ledger().Leave(car_id, epoch, reason);
}

void ManagerPort::Audit(AuditKind kind, const std::optional<std::string>& car_id,
                        std::optional<VertexId> vertex, const std::string& detail,
                        const ManagerChange& state) {
  if (Status s = core_.ledger().Record(kind, car_id, vertex, detail, state); !s.ok()) {
    spdlog::error("event=audit_failed kind={} car={} why=\"{}\"", AuditKindName(kind),
                  car_id.value_or("-"), s.message());
  }
}

void ManagerPort::SaveState(const ManagerChange& state) {
  if (Status s = core_.ledger().SaveManager(state); !s.ok()) {
    spdlog::error("event=manager_state_failed why=\"{}\"", s.message());
  }
}

int ManagerPort::StopNewGrants(const std::string& reason) {
  // The ledger stops promoting waiters first, on its writer thread: a waiter
  // granted between the snapshot below and its withdrawal would hold a path
  // that no car is ever told to drive, and the shutdown would wait its whole
  // deadline for that car. Only then are the waiting calls woken to give up:
  // one that withdrew before the close would promote the waiter behind it
  // (admin_test checks close_grants < withdraw).
  if (Status closed = core_.ledger().CloseGrants(reason); !closed.ok()) {
    spdlog::error("event=close_grants_failed why=\"{}\"", closed.message());
  }
  core_.ShutDownLot(reason);
  // Waiting requests are given up: their waiting calls wake and answer
  // FAILED_PRECONDITION; a manager dispatch that waited is simply dropped.
  const LedgerSnapshot snap = core_.ledger().Snapshot();
  int withdrawn = 0;
  for (const RequestRecord& r : snap.waiting) {
    for (const CarRecord& c : snap.cars) {
      if (c.car_id != r.car_id) continue;
      core_.board().Forget(r.request_id);
      if (core_.ledger().Withdraw(c.car_id, c.epoch, r.request_id, "lot shutdown").ok()) {
        ++withdrawn;
      }
    }
  }
  return withdrawn;
}

void ManagerPort::LotStopped() { core_.LotStopped(); }

}  // namespace valet::rpc
