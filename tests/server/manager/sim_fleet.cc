#include "tests/server/manager/sim_fleet.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "server/audit/audit_replay.h"
#include "server/planner/planner.h"

namespace valet::manager_testing {

SimFleet::SimFleet(const Lot& lot, const std::string& db_path, ManagerOptions manager)
    : lot_(lot), db_path_(db_path) {
  // NORMAL sync: a commit survives a process crash, which is all a test in
  // simulated time needs; FULL would make thousands of lot-days fsync-bound.
  SqliteOptions sqlite;
  sqlite.synchronous = SqliteOptions::Sync::kNormal;
  auto store = SqliteStore::Open(db_path, sqlite);
  EXPECT_TRUE(store.ok()) << store.status().ToString();
  LedgerOptions options;
  options.now_ms = [this] { return now_ms_; };
  options.listener.on_granted = [this](RequestId, const Grant&) {
    std::lock_guard lock(mu_);
    ++grants_;
  };
  options.listener.on_deadlock = [this](const std::vector<std::string>&) {
    std::lock_guard lock(mu_);
    ++blockage_reports_;
    blockage_pending_ = true;
  };
  options.listener.on_handoff = [this](const HandOff&) {
    std::lock_guard lock(mu_);
    ++handoffs_;
  };
  options.listener.on_cut = [this](const Cut&) {
    std::lock_guard lock(mu_);
    ++cuts_;
  };
  options.listener.on_stall = [this](const Stall&) {
    std::lock_guard lock(mu_);
    ++blockage_reports_;
    blockage_pending_ = true;
  };
  // As the server's Outlets do: the rows no car report carries reach the
  // manager as OnLotChanged.
  options.listener.on_audit = [this](const AuditRecord& row) {
    if (!MayUnblockDecisions(row.kind)) return;
    std::lock_guard lock(mu_);
    lot_change_pending_ = true;
  };
  auto ledger = Ledger::Open(lot, std::move(store).value(), std::move(options));
  EXPECT_TRUE(ledger.ok()) << ledger.status().ToString();
  ledger_ = std::move(ledger).value();
  manager.auto_dropoff = true;
  manager_ = std::make_unique<ParkingManager>(lot, *this, [this] { return now_ms_; }, manager);
}

SimFleet::~SimFleet() {
  manager_.reset();
  ledger_.reset();
}

std::uint64_t SimFleet::grants() const {
  std::lock_guard lock(mu_);
  return grants_;
}

std::uint64_t SimFleet::handoffs() const {
  std::lock_guard lock(mu_);
  return handoffs_;
}

std::uint64_t SimFleet::cuts() const {
  std::lock_guard lock(mu_);
  return cuts_;
}

std::string SimFleet::VerifyLog() const {
  auto source = SqliteAuditSource::Open(db_path_);
  if (!source.ok()) return source.status().ToString();
  auto verdict = VerifyAudit(**source);
  if (!verdict.ok()) return verdict.status().ToString();
  std::string out;
  if (verdict->chain_break) out += "chain: " + *verdict->chain_break + "\n";
  for (const auto& v : verdict->violations) out += v.what + "\n";
  for (const auto& m : verdict->holds_mismatch) out += m + "\n";
  return out;
}

int SimFleet::TakeBlockageReports() {
  std::lock_guard lock(mu_);
  const int n = blockage_reports_;
  blockage_reports_ = 0;
  return n;
}

void SimFleet::DeliverReports() {
  // The server hands the ledger's stall and deadlock reports to the manager
  // on its own thread; here, after the operation that caused them. The
  // writer answers a call before it announces the call's rows, so a call
  // that changes nothing, queued behind them, first waits until every row
  // has been heard: simulated time must not run on past an unblock whose
  // row has not reached the manager yet (the rush-hour test's seed 40 on
  // gen-200 did, for 480 steps).
  (void)ledger_->Withdraw("", 0, 0, "barrier");
  bool pending = false;
  bool changed = false;
  {
    std::lock_guard lock(mu_);
    pending = blockage_pending_;
    blockage_pending_ = false;
    changed = lot_change_pending_;
    lot_change_pending_ = false;
  }
  if (pending) manager_->OnStall();
  if (changed) manager_->OnLotChanged();
}

Status SimFleet::Enter(const std::string& car_id, VertexId vertex, double battery) {
  auto session = ledger_->Attach(car_id, vertex);
  if (!session.ok()) return session.status();
  cars_[car_id] = Car{session->epoch, battery, false, false};
  manager_->OnEntered(car_id, session->epoch, vertex, battery, session->resumed);
  DeliverReports();
  return Status::Ok();
}

void SimFleet::Step() {
  now_ms_ += 1000;
  const LedgerSnapshot snap = ledger_->Snapshot();
  for (const GrantRecord& g : snap.active_grants) Drive(g, snap);
  for (auto& [id, car] : cars_) {
    if (!car.charging) continue;
    car.battery = std::min(1.0, car.battery + 0.1);
    manager_->OnBattery(id, car.battery);
    DeliverReports();
  }
  std::vector<std::pair<std::string, Epoch>> leaving;
  for (const auto& [id, car] : cars_) {
    if (car.handed_over) leaving.emplace_back(id, car.epoch);
  }
  for (const auto& [id, epoch] : leaving) {
    manager_->OnSessionEnded(id, epoch, "the user drove away");
    DeliverReports();
  }
  manager_->Tick();
  DeliverReports();
}

void SimFleet::Drive(const GrantRecord& grant, const LedgerSnapshot& snap) {
  auto car = cars_.find(grant.car_id);
  if (car == cars_.end()) return;
  car->second.charging = false;
  std::map<VertexId, const HoldRecord*> mine;
  for (const HoldRecord& h : snap.holds) {
    if (h.holder == grant.car_id) mine[h.vertex_id] = &h;
  }
  std::optional<std::size_t> at;
  for (std::size_t i = 0; i < grant.path.size(); ++i) {
    auto h = mine.find(grant.path[i]);
    if (h != mine.end() && h->second->kind == HoldKind::kOccupied) at = i;
  }
  if (!at || *at + 1 >= grant.path.size()) return;
  const VertexId next = grant.path[*at + 1];
  // Pipelined (rules.h F3): a vertex it claims is not its own until the car
  // ahead has left it and it was handed over; until then it waits here.
  if (mine.count(next) == 0) return;
  const Epoch epoch = car->second.epoch;
  // As a real car reports: it leaves the radius of where it stood (and of
  // anything else behind it) before it reaches the next vertex.
  for (const auto& [v, h] : mine) {
    if (h->kind != HoldKind::kOccupied) continue;
    Status released = ledger_->Release(grant.car_id, epoch, v);
    ASSERT_TRUE(released.ok()) << grant.car_id << " release " << v << ": " << released.ToString();
    manager_->OnDeparted(grant.car_id, v);
    DeliverReports();
  }
  Status arrived = ledger_->Arrive(grant.car_id, epoch, next);
  ASSERT_TRUE(arrived.ok()) << grant.car_id << " arrive " << next << ": " << arrived.ToString()
                            << " grant " << grant.grant_id << " " << FormatPath(grant.path);
  manager_->OnArrived(grant.car_id, next);
  DeliverReports();
}

LotView SimFleet::View() {
  const LedgerSnapshot snap = ledger_->Snapshot();
  LotView view;
  for (const HoldRecord& h : snap.holds) view.held.insert(h.vertex_id);
  for (const GrantRecord& g : snap.active_grants) view.booked.insert(g.path.back());
  for (const RequestRecord& r : snap.waiting) view.booked.insert(r.path.back());
  for (const Stall& s : snap.stalls) view.stalls.push_back({s.car_id, s.path, s.blocker, s.at});
  view.deadlocks = snap.deadlocks;
  for (const CarRecord& c : snap.cars) {
    if (!c.active) continue;
    CarView car;
    car.car_id = c.car_id;
    car.epoch = c.epoch;
    car.connected = !c.lost;
    for (const HoldRecord& h : snap.holds) {
      if (h.holder != c.car_id) continue;
      if (h.kind == HoldKind::kOccupied && car.vertex == 0) car.vertex = h.vertex_id;
      if (h.kind == HoldKind::kReserved) car.ahead.push_back(h.vertex_id);
    }
    for (const RequestRecord& r : snap.waiting) {
      if (r.car_id == c.car_id) car.waiting = r.path;
    }
    view.cars[c.car_id] = std::move(car);
  }
  return view;
}

Status SimFleet::Dispatch(const std::string& car_id, VertexId target, const std::string&) {
  auto car = cars_.find(car_id);
  if (car == cars_.end()) return Status::NotFound("unknown car " + car_id);
  const LedgerSnapshot snap = ledger_->Snapshot();
  std::optional<VertexId> from;
  PlanOptions options;
  for (const HoldRecord& h : snap.holds) {
    if (h.holder == car_id) {
      if (h.kind == HoldKind::kOccupied && !from) from = h.vertex_id;
      continue;
    }
    // As the server plans (car_planning.cc): around cars that stand still.
    if (h.vertex_id != target && h.kind != HoldKind::kReserved) options.avoid.insert(h.vertex_id);
  }
  if (!from) return Status::FailedPrecondition(car_id + " occupies no vertex");
  auto path = PlanPath(lot_, *from, target, options);
  if (!path.ok()) path = PlanPath(lot_, *from, target);
  if (!path.ok()) return path.status();
  if (path->size() < 2) return Status::FailedPrecondition(car_id + " already stands on it");
  auto outcome = ledger_->Reserve({car_id, car->second.epoch, *path, true});
  DeliverReports();
  return outcome.ok() ? Status::Ok() : outcome.status();
}

Status SimFleet::Withdraw(const std::string& car_id, const std::string& reason) {
  const LedgerSnapshot snap = ledger_->Snapshot();
  for (const RequestRecord& r : snap.waiting) {
    if (r.car_id == car_id) {
      Status s = ledger_->Withdraw(car_id, cars_.at(car_id).epoch, r.request_id, reason);
      DeliverReports();
      return s;
    }
  }
  return Status::Ok();
}

bool SimFleet::Tell(const std::string& car_id, CarCommand command, const std::string&) {
  auto car = cars_.find(car_id);
  if (car == cars_.end()) return false;
  if (command == CarCommand::kCharge) car->second.charging = true;
  if (command == CarCommand::kHandOver) car->second.handed_over = true;
  return true;
}

Status SimFleet::Leave(const std::string& car_id, Epoch epoch, const std::string& reason) {
  Status left = ledger_->Leave(car_id, epoch, reason);
  if (left.ok()) cars_.erase(car_id);
  return left;
}

void SimFleet::Audit(AuditKind kind, const std::optional<std::string>& car_id,
                     std::optional<VertexId> vertex, const std::string& detail,
                     const ManagerChange& state) {
  // As the server's port: the manager's durable state goes in the same
  // transaction as its audit row.
  Status s = ledger_->Record(kind, car_id, vertex, detail, state);
  EXPECT_TRUE(s.ok()) << kind << ": " << s.ToString();
}

void SimFleet::SaveState(const ManagerChange& state) {
  Status s = ledger_->SaveManager(state);
  EXPECT_TRUE(s.ok()) << "save manager state: " << s.ToString();
}

int SimFleet::StopNewGrants(const std::string& reason) {
  (void)ledger_->CloseGrants(reason);
  int withdrawn = 0;
  for (const RequestRecord& r : ledger_->Snapshot().waiting) {
    if (ledger_->Withdraw(r.car_id, cars_.at(r.car_id).epoch, r.request_id, reason).ok()) {
      ++withdrawn;
    }
  }
  return withdrawn;
}

}  // namespace valet::manager_testing
