#include "bench/lotday/day_sim.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <utility>

#include "server/planner/planner.h"
#include "server/store/sqlite_store.h"

namespace valet::bench::lotday {
namespace {

std::int64_t Ms(double s) { return static_cast<std::int64_t>(std::llround(s * 1000.0)); }

std::optional<PickupId> ParsePickupId(const std::string& detail) {
  const auto at = detail.find("pickup=");
  if (at == std::string::npos) return std::nullopt;
  try {
    return static_cast<PickupId>(std::stoull(detail.substr(at + 7)));
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

}  // namespace

DaySim::DaySim(const Lot& lot, const Demand& demand, const SimParams& params, const std::string& db_path)
    : lot_(lot), demand_(demand), params_(params) {
  // NORMAL sync: a commit survives a process crash, all a model in
  // simulated time needs; FULL would make the day fsync-bound.
  SqliteOptions sqlite;
  sqlite.synchronous = SqliteOptions::Sync::kNormal;
  auto store = SqliteStore::Open(db_path, sqlite);
  if (!store.ok()) throw std::runtime_error("lotday: " + store.status().ToString());
  LedgerOptions options;
  options.now_ms = [this] { return now_ms_.load(); };
  options.listener.on_granted = [this](RequestId, const Grant&) { moved_ = true; };
  options.listener.on_handoff = [this](const HandOff&) { moved_ = true; };
  options.listener.on_cut = [this](const Cut&) { moved_ = true; };
  options.listener.on_deadlock = [this](const std::vector<std::string>&) {
    ++deadlocks_;
    blockage_pending_ = true;
  };
  options.listener.on_stall = [this](const Stall&) {
    ++stalls_;
    blockage_pending_ = true;
  };
  // As the server's Outlets do: the rows no car report carries reach the
  // manager as OnLotChanged.
  options.listener.on_audit = [this](const AuditRecord& row) {
    moved_ = true;
    if (MayUnblockDecisions(row.kind)) lot_change_pending_ = true;
  };
  auto ledger = Ledger::Open(lot, std::move(store).value(), std::move(options));
  if (!ledger.ok()) throw std::runtime_error("lotday: " + ledger.status().ToString());
  ledger_ = std::move(ledger).value();
  ManagerOptions manager;
  manager.auto_dropoff = false;  // the model calls DropOff once the car has entered
  manager.pickup_policy = params_.policy;
  manager_ = std::make_unique<ParkingManager>(lot, *this, [this] { return now_ms_.load(); }, manager);

  dropoffs_ = lot.WithRole(Role::kDropoff);
  bays_.assign(dropoffs_.size(), std::string());
  result_.chargers = static_cast<int>(lot.WithRole(Role::kCharging).size());
  result_.pickup_vertices = static_cast<int>(lot.WithRole(Role::kPickup).size());
  if (dropoffs_.empty() || result_.pickup_vertices == 0) {
    throw std::runtime_error("lotday: lot " + lot.name() + " has no drop-off or no pick-up vertex");
  }
}

DaySim::~DaySim() {
  manager_.reset();
  ledger_.reset();
}

double DaySim::RadiusS() const { return lot_.policy().vertex_radius / params_.speed; }

double DaySim::DwellS(const std::string& car_id, int what) const {
  std::uint64_t h = std::hash<std::string>{}(car_id);
  Rng rng(params_.seed * 0x2545F4914F6CDD1DULL ^ h ^ (static_cast<std::uint64_t>(what) << 56));
  return rng.Uniform(params_.dwell_min_s, params_.dwell_max_s);
}

double DaySim::UnloadedS(VertexId from, VertexId to) {
  auto [it, fresh] = unloaded_.try_emplace({from, to}, 0.0);
  if (fresh) {
    auto path = PlanPath(lot_, from, to);
    it->second = path.ok() ? PathLength(lot_, *path) / params_.speed : 0.0;
  }
  return it->second;
}

void DaySim::Error(const std::string& what) {
  if (result_.errors++ == 0) result_.first_error = what;
}

void DaySim::Schedule(std::int64_t at_ms, Ev kind, const std::string& car, VertexId vertex, bool any) {
  events_.push(Event{at_ms, seq_++, kind, car, vertex, any});
}

DayResult DaySim::Run() {
  const auto wall_start = std::chrono::steady_clock::now();
  // Rush: the cars stand on parking spots before the first request.
  if (!demand_.parked.empty()) {
    std::vector<VertexId> spots = lot_.WithRole(Role::kParking);
    Rng rng(params_.seed ^ 0xC0FFEEULL);
    for (std::size_t i = spots.size(); i > 1; --i) std::swap(spots[i - 1], spots[rng.Next() % i]);
    if (demand_.parked.size() > spots.size()) {
      throw std::runtime_error("lotday: " + std::to_string(demand_.parked.size()) + " cars, but " + lot_.name() +
                               " has " + std::to_string(spots.size()) + " parking spots");
    }
    for (std::size_t i = 0; i < demand_.parked.size(); ++i) {
      const ParkedAtStart& p = demand_.parked[i];
      Car& car = cars_[p.car_id];
      car.battery = p.battery;
      Enter(p.car_id, spots[i]);
    }
  }
  for (const Arrival& a : demand_.arrivals) {
    cars_[a.car_id].battery = a.battery;
    Schedule(Ms(a.at_s), Ev::kUserArrives, a.car_id);
  }
  for (const PickupAsk& p : demand_.pickups) Schedule(Ms(p.at_s), Ev::kAskPickup, p.car_id, 0, p.any);
  script_events_left_ = demand_.arrivals.size() + demand_.pickups.size();
  double script_end_s = 0;
  if (!demand_.arrivals.empty()) script_end_s = std::max(script_end_s, demand_.arrivals.back().at_s);
  if (!demand_.pickups.empty()) script_end_s = std::max(script_end_s, demand_.pickups.back().at_s);
  const std::int64_t hard_end = Ms(script_end_s + params_.drain_limit_h * 3600.0);

  std::int64_t last_tick = -1;
  while (true) {
    Kick();
    if (Drained()) break;
    const std::optional<std::int64_t> deadline = manager_->NextDeadline();
    const std::int64_t next_event = events_.empty() ? INT64_MAX : events_.top().at_ms;
    if (deadline) {
      const std::int64_t due = std::max({*deadline, last_tick + 1, now_ms_.load()});
      if (due <= next_event && due <= hard_end) {
        now_ms_ = due;
        last_tick = due;
        manager_->Tick();
        Deliver();
        continue;
      }
    }
    if (events_.empty() || next_event > hard_end) break;
    Event e = events_.top();
    events_.pop();
    now_ms_ = std::max(now_ms_.load(), e.at_ms);
    Handle(e);
    Deliver();
  }
  for (auto& [id, car] : cars_) {
    if (car.charging) StopCharging(car);
    if (car.in_lot && !car.gone) ++result_.cars_left_in_lot;
  }
  result_.end_s = static_cast<double>(now_ms_) / 1000.0;
  result_.deadlocks = deadlocks_;
  result_.stalls = stalls_;
  result_.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return result_;
}

bool DaySim::Drained() const {
  if (script_events_left_ > 0 || drive_offs_pending_ > 0) return false;
  if (!manager_->pickups().empty()) return false;
  if (static_cast<int>(result_.pickups.size()) < result_.pickups_requested) return false;
  for (const auto& [id, car] : cars_) {
    if (car.in_lot && !car.gone) return false;
  }
  return entrance_.empty();
}

void DaySim::Deliver() {
  // The ledger's writer answers a call before it announces the call's rows
  // to the listener; a call that fails without changing anything, queued
  // behind them, returns once they have all been heard. Without it the
  // flags below would depend on thread timing, and so would the day.
  (void)ledger_->Withdraw("", 0, 0, "barrier");
  // The server hands the ledger's stall and deadlock reports to the manager
  // on its own thread; here, after the event that caused them.
  if (blockage_pending_.exchange(false)) manager_->OnStall();
  if (lot_change_pending_.exchange(false)) manager_->OnLotChanged();
}

void DaySim::Handle(const Event& e) {
  switch (e.kind) {
    case Ev::kUserArrives:
      --script_events_left_;
      return UserArrives(e.car);
    case Ev::kEnter:
      return Enter(e.car, e.vertex);
    case Ev::kAskPickup:
      return AskPickup(e.car, e.any);
    case Ev::kDepart:
      return Depart(e.car, e.vertex);
    case Ev::kArrive:
      return Arrive(e.car, e.vertex);
    case Ev::kCentre: {
      auto it = cars_.find(e.car);
      if (it != cars_.end()) it->second.moving = false;
      moved_ = true;
      return;
    }
    case Ev::kBattery: {
      auto it = cars_.find(e.car);
      if (it == cars_.end() || it->second.gone || !it->second.charging) return;
      Car& car = it->second;
      car.battery = std::min(1.0, car.battery + params_.charge_per_hour * 60.0 / 3600.0);
      if (car.battery >= 1.0) StopCharging(car);
      manager_->OnBattery(e.car, car.battery);
      if (car.charging) Schedule(now_ms_ + 60000, Ev::kBattery, e.car);
      return;
    }
    case Ev::kDriveOff:
      return DriveOff(e.car, e.vertex);
  }
}

void DaySim::UserArrives(const std::string& car_id) {
  cars_[car_id].arrived_ms = now_ms_;
  for (std::size_t b = 0; b < bays_.size(); ++b) {
    if (bays_[b].empty()) return TakeBay(car_id, static_cast<int>(b));
  }
  entrance_.push_back(car_id);
  result_.entrance_queue_max = std::max(result_.entrance_queue_max, static_cast<int>(entrance_.size()));
}

void DaySim::TakeBay(const std::string& car_id, int bay) {
  bays_[static_cast<std::size_t>(bay)] = car_id;
  cars_[car_id].bay = bay;
  Schedule(now_ms_ + Ms(DwellS(car_id, 1)), Ev::kEnter, car_id, dropoffs_[static_cast<std::size_t>(bay)]);
}

void DaySim::Enter(const std::string& car_id, VertexId vertex) {
  Car& car = cars_[car_id];
  auto session = ledger_->Attach(car_id, vertex);
  if (!session.ok()) return Error("attach " + car_id + ": " + session.status().ToString());
  car.epoch = session->epoch;
  car.at = vertex;
  car.in_lot = true;
  manager_->OnEntered(car_id, session->epoch, vertex, car.battery, session->resumed);
  Deliver();
  if (car.bay >= 0) {
    auto outcome = manager_->DropOff(car_id);
    if (!outcome.ok()) Error("drop-off " + car_id + ": " + outcome.status().ToString());
  }
  moved_ = true;
}

void DaySim::AskPickup(const std::string& car_id, bool any) {
  auto it = cars_.find(car_id);
  const bool known = it != cars_.end();
  if (!any && known && !it->second.in_lot && !it->second.gone) {
    // Its user came back before the car was in: ask again in a minute.
    Schedule(now_ms_ + 60000, Ev::kAskPickup, car_id, 0, any);
    return;
  }
  --script_events_left_;
  std::optional<std::string> who;
  if (!any && known && !it->second.gone) who = car_id;
  auto outcome = manager_->RequestPickup(who);
  if (!outcome.ok() && who) {
    // Its car was taken by a user who asked for any (it is going to pick-up
    // or has left): this user takes any car too.
    who.reset();
    outcome = manager_->RequestPickup(who);
  }
  if (!outcome.ok()) return Error("pick-up for " + car_id + ": " + outcome.status().ToString());
  ++result_.pickups_requested;
  if (!who) ++result_.pickups_as_any;
  Request& r = requests_[outcome->pickup_id];
  r.at_ms = now_ms_;
  for (const auto& [id, car] : cars_) {
    if (car.in_lot && !car.gone) {
      r.where[id] = car.at;
      r.charging[id] = car.charging;
    }
  }
  // A request served at once had its hand-over row only later; nothing to do here.
}

void DaySim::StopCharging(Car& car) {
  if (!car.charging) return;
  car.charging = false;
  result_.charging_s += static_cast<double>(now_ms_ - car.charging_since) / 1000.0;
}

void DaySim::Kick() {
  if (!moved_.exchange(false)) return;
  const LedgerSnapshot snap = ledger_->Snapshot();
  std::map<std::string, std::vector<const HoldRecord*>> holds;
  for (const HoldRecord& h : snap.holds) holds[h.holder].push_back(&h);
  for (const GrantRecord& g : snap.active_grants) {
    auto it = cars_.find(g.car_id);
    if (it == cars_.end()) continue;
    Car& car = it->second;
    if (car.moving || car.gone || car.handed_over || !car.in_lot) continue;
    auto at = std::find(g.path.begin(), g.path.end(), car.at);
    if (at == g.path.end() || at + 1 == g.path.end()) continue;
    const VertexId next = *(at + 1);
    // Pipelined (rules.h F3): a vertex it claims is not its own until the
    // car ahead has left it; until then it waits at this centre.
    const auto& mine = holds[g.car_id];
    const bool own = std::any_of(mine.begin(), mine.end(), [&](const HoldRecord* h) { return h->vertex_id == next; });
    if (!own) continue;
    StopCharging(car);
    car.moving = true;
    const double length_s = lot_.Distance(car.at, next) / params_.speed;
    const double radius_s = std::min(RadiusS(), length_s / 2.0 - 0.001);
    Schedule(now_ms_ + Ms(radius_s), Ev::kDepart, g.car_id, car.at);
    Schedule(now_ms_ + Ms(length_s - radius_s), Ev::kArrive, g.car_id, next);
    Schedule(now_ms_ + Ms(length_s), Ev::kCentre, g.car_id, next);
  }
}

void DaySim::Depart(const std::string& car_id, VertexId vertex) {
  Car& car = cars_[car_id];
  if (car.gone) return;
  Status released = ledger_->Release(car_id, car.epoch, vertex);
  if (!released.ok()) Error("release " + car_id + " at " + std::to_string(vertex) + ": " + released.ToString());
  manager_->OnDeparted(car_id, vertex);
  if (car.bay >= 0 && dropoffs_[static_cast<std::size_t>(car.bay)] == vertex) {
    result_.dropoff_waits_s.push_back(static_cast<double>(now_ms_ - car.arrived_ms) / 1000.0);
    bays_[static_cast<std::size_t>(car.bay)].clear();
    const int bay = car.bay;
    car.bay = -1;
    if (!entrance_.empty()) {
      const std::string next = entrance_.front();
      entrance_.pop_front();
      TakeBay(next, bay);
    }
  }
}

void DaySim::Arrive(const std::string& car_id, VertexId vertex) {
  Car& car = cars_[car_id];
  if (car.gone) return;
  Status arrived = ledger_->Arrive(car_id, car.epoch, vertex);
  if (!arrived.ok()) {
    Error("arrive " + car_id + " at " + std::to_string(vertex) + ": " + arrived.ToString());
    return;
  }
  car.at = vertex;
  manager_->OnArrived(car_id, vertex);
}

void DaySim::DriveOff(const std::string& car_id, VertexId vertex) {
  --drive_offs_pending_;
  // The user drove out of the pick-up vertex's radius: the manager lets the
  // car leave the lot (Leave, below).
  manager_->OnDeparted(car_id, vertex);
  Car& car = cars_[car_id];
  if (!car.gone) Error("the manager did not let " + car_id + " leave after its hand-over");
}

// ---- FleetPort

LotView DaySim::View() {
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
    view.cars[c.car_id] = std::move(car);
  }
  for (const HoldRecord& h : snap.holds) {
    auto it = view.cars.find(h.holder);
    if (it == view.cars.end()) continue;
    if (h.kind == HoldKind::kOccupied && it->second.vertex == 0) it->second.vertex = h.vertex_id;
    if (h.kind == HoldKind::kReserved) it->second.ahead.push_back(h.vertex_id);
  }
  for (const RequestRecord& r : snap.waiting) {
    auto it = view.cars.find(r.car_id);
    if (it != view.cars.end()) it->second.waiting = r.path;
  }
  return view;
}

Status DaySim::Dispatch(const std::string& car_id, VertexId target, const std::string&) {
  auto car = cars_.find(car_id);
  if (car == cars_.end() || car->second.gone) return Status::NotFound("unknown car " + car_id);
  const LedgerSnapshot snap = ledger_->Snapshot();
  std::optional<VertexId> from;
  PlanOptions options;
  for (const HoldRecord& h : snap.holds) {
    if (h.holder == car_id) {
      if (h.kind == HoldKind::kOccupied && !from) from = h.vertex_id;
      continue;
    }
    // As the server plans: around cars that stand still.
    if (h.vertex_id != target && h.kind != HoldKind::kReserved) options.avoid.insert(h.vertex_id);
  }
  if (!from) return Status::FailedPrecondition(car_id + " occupies no vertex");
  auto path = PlanPath(lot_, *from, target, options);
  if (!path.ok()) path = PlanPath(lot_, *from, target);
  if (!path.ok()) return path.status();
  if (path->size() < 2) return Status::FailedPrecondition(car_id + " already stands on it");
  auto outcome = ledger_->Reserve({car_id, car->second.epoch, *path, true});
  moved_ = true;
  return outcome.ok() ? Status::Ok() : outcome.status();
}

Status DaySim::Withdraw(const std::string& car_id, const std::string& reason) {
  const LedgerSnapshot snap = ledger_->Snapshot();
  for (const RequestRecord& r : snap.waiting) {
    if (r.car_id == car_id) return ledger_->Withdraw(car_id, cars_.at(car_id).epoch, r.request_id, reason);
  }
  return Status::Ok();
}

bool DaySim::Tell(const std::string& car_id, CarCommand command, const std::string&) {
  auto it = cars_.find(car_id);
  if (it == cars_.end() || it->second.gone) return false;
  Car& car = it->second;
  if (command == CarCommand::kCharge && !car.charging && car.battery < 1.0) {
    car.charging = true;
    car.charging_since = now_ms_;
    Schedule(now_ms_ + 60000, Ev::kBattery, car_id);
  }
  if (command == CarCommand::kHandOver && !car.handed_over) {
    car.handed_over = true;
    StopCharging(car);
    ++drive_offs_pending_;
    Schedule(now_ms_ + Ms(DwellS(car_id, 2) + RadiusS()), Ev::kDriveOff, car_id, car.at);
  }
  return true;
}

Status DaySim::Leave(const std::string& car_id, Epoch epoch, const std::string& reason) {
  Status left = ledger_->Leave(car_id, epoch, reason);
  if (left.ok()) {
    Car& car = cars_[car_id];
    StopCharging(car);
    car.gone = true;
  }
  return left;
}

void DaySim::Audit(AuditKind kind, const std::optional<std::string>& car_id, std::optional<VertexId> vertex,
                   const std::string& detail, const ManagerChange& state) {
  if (kind == AuditKind::kMissionDone) ++result_.missions_done;
  if (kind == AuditKind::kMakeRoom) ++result_.make_room;
  if (kind == AuditKind::kHandover && car_id && vertex) {
    const std::optional<PickupId> id = ParsePickupId(detail);
    auto r = id ? requests_.find(*id) : requests_.end();
    if (r == requests_.end()) {
      Error("hand-over row without a known pick-up: " + detail);
    } else {
      PickupSample s;
      s.requested_s = static_cast<double>(r->second.at_ms) / 1000.0;
      s.wait_s = static_cast<double>(now_ms_ - r->second.at_ms) / 1000.0;
      auto from = r->second.where.find(*car_id);
      s.unloaded_s = UnloadedS(from == r->second.where.end() ? *vertex : from->second, *vertex);
      s.battery = cars_[*car_id].battery;
      s.was_charging = r->second.charging[*car_id];
      result_.pickups.push_back(s);
      requests_.erase(r);
    }
  }
  // As the server's port: the manager's durable state goes in the same
  // transaction as its audit row.
  Status s = ledger_->Record(kind, car_id, vertex, detail, state);
  if (!s.ok()) Error("record: " + s.ToString());
}

void DaySim::SaveState(const ManagerChange& state) {
  Status s = ledger_->SaveManager(state);
  if (!s.ok()) Error("save manager state: " + s.ToString());
}

int DaySim::StopNewGrants(const std::string& reason) {
  (void)ledger_->CloseGrants(reason);
  int withdrawn = 0;
  for (const RequestRecord& r : ledger_->Snapshot().waiting) {
    if (ledger_->Withdraw(r.car_id, cars_.at(r.car_id).epoch, r.request_id, reason).ok()) ++withdrawn;
  }
  return withdrawn;
}

}  // namespace valet::bench::lotday
