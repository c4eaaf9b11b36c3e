#include "bench/fleet/fleet_sim.h"

#include <algorithm>
#include <chrono>
#include <optional>
#include <queue>
#include <stdexcept>
#include <unordered_set>

#include "server/planner/planner.h"

namespace valet::bench {
namespace {

constexpr int kNobody = -1;
constexpr std::uint64_t kMaxEvents = 50'000'000;  // a runaway model is a stall, not a hang

enum class Phase { kParked, kWaitGrant, kWaitEnter, kObstructed, kDriving, kTowed, kDone };
enum class Kind { kMissionStart, kStep, kLeft, kArrive, kResume, kTow, kTowReturn };

struct Event {
  double t;
  std::uint64_t seq;
  Kind kind;
  int car;
  VertexId vertex;
  bool operator>(const Event& o) const { return t != o.t ? t > o.t : seq > o.seq; }
};

struct Car {
  VertexId at = 0;
  VertexId start = 0;   // claimed until the mission ends
  VertexId target = 0;  // claimed from the mission's start on
  std::vector<VertexId> path;
  std::size_t index = 0;  // path[index] == at while stepping
  std::vector<double> clear_s, obstruction_s;  // per step, leaving path[i]
  bool obstruction_met = false;
  int mission = 0;
  int attempt = 0;
  Phase phase = Phase::kParked;
  double wait_since = 0;
  double mission_wait = 0;
  double mission_solo = 0;  // the dwell before the mission
  double attempt_solo = 0;  // the current attempt's drive alone (no waits)
  double solo_total = 0;
  double finished_at = 0;
};

class Sim final : public FleetWorld {
 public:
  Sim(const Lot& lot, int cars, const ScriptParams& script, const StrategyFactory& make)
      : lot_(lot), p_(script), cars_(static_cast<std::size_t>(cars)),
        claim_(lot.vertices().size(), kNobody), path_use_(lot.vertices().size(), 0) {
    for (const Vertex& v : lot.vertices()) {
      if (v.role != Role::kNone) spots_.push_back(v.id);
    }
    strategy_ = make(*this);
    run_.strategy = strategy_->name();
    run_.cars = cars;
  }

  FleetRun Run() {
    const auto wall = std::chrono::steady_clock::now();
    PlaceCars();
    std::uint64_t events = 0;
    while (!queue_.empty() && ++events < kMaxEvents) {
      const Event e = queue_.top();
      queue_.pop();
      now_ = e.t;
      Handle(e);
    }
    run_.stalled = finished_ < static_cast<int>(cars_.size());
    double slowest_alone = 0, makespan = 0;
    for (const Car& c : cars_) {
      slowest_alone = std::max(slowest_alone, c.solo_total);
      makespan = std::max(makespan, c.finished_at);
    }
    run_.makespan_s = run_.stalled ? now_ : makespan;
    run_.lower_bound_s = slowest_alone;
    run_.wait_mean_s = waits_.empty() ? 0 : wait_sum_ / static_cast<double>(waits_.size());
    run_.wait_max_s = waits_.empty() ? 0 : *std::max_element(waits_.begin(), waits_.end());
    run_.ledger_deadlocks = strategy_->reported_deadlocks();
    run_.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall).count();
    return run_;
  }

  void Resume(int car) override { Push(now_, Kind::kResume, car); }

  void Deadlock(const std::vector<int>& cycle) override {
    ++run_.deadlocks;
    Push(now_, Kind::kTow, *std::max_element(cycle.begin(), cycle.end()));
  }

 private:
  Car& C(int car) { return cars_[static_cast<std::size_t>(car)]; }
  std::size_t Index(VertexId v) const { return lot_.IndexOf(v); }

  void Push(double t, Kind kind, int car, VertexId vertex = 0) {
    queue_.push(Event{t, ++seq_, kind, car, vertex});
  }

  // Distinct spots, picked by the script, the same for every strategy.
  void PlaceCars() {
    std::vector<VertexId> spots = spots_;
    ScriptStream s(p_.seed, -1, 0, 0);
    for (std::size_t i = spots.size(); i > 1; --i) {
      std::swap(spots[i - 1], spots[static_cast<std::size_t>(s.Next() % i)]);
    }
    if (spots.size() < cars_.size()) throw std::runtime_error("fleet model: more cars than spots");
    for (std::size_t i = 0; i < cars_.size(); ++i) {
      Car& c = cars_[i];
      c.at = c.start = spots[i];
      claim_[Index(c.at)] = static_cast<int>(i);
      strategy_->Join(static_cast<int>(i), c.at);
      ScheduleMission(static_cast<int>(i));
    }
  }

  void ScheduleMission(int car) {
    Car& c = C(car);
    ScriptStream s(p_.seed, car, c.mission, 0);
    const double dwell = s.Uniform(p_.dwell_min_s, p_.dwell_max_s);
    c.mission_solo = dwell;
    c.mission_wait = 0;
    c.attempt = 0;
    c.phase = Phase::kParked;
    Push(now_ + dwell, Kind::kMissionStart, car);
  }

  void Handle(const Event& e) {
    Car& c = C(e.car);
    switch (e.kind) {
      case Kind::kMissionStart: return StartMission(e.car);
      case Kind::kStep: return Step(e.car);
      case Kind::kLeft: return strategy_->Left(e.car, e.vertex);
      case Kind::kArrive: return Arrive(e.car, e.vertex);
      case Kind::kResume:
        if (c.phase == Phase::kWaitGrant) return Granted(e.car);
        if (c.phase == Phase::kWaitEnter) return Depart(e.car);
        return;  // a car towed meanwhile
      case Kind::kTow: return Tow(e.car);
      case Kind::kTowReturn: return TowReturn(e.car);
    }
  }

  void StartMission(int car) {
    Car& c = C(car);
    std::vector<VertexId> free;
    for (VertexId v : spots_) {
      if (claim_[Index(v)] == kNobody && path_use_[Index(v)] == 0) free.push_back(v);
    }
    if (free.empty()) {  // cannot happen under FleetCapacity; retried when a mission ends
      waiting_for_spot_.push_back(car);
      return;
    }
    ScriptStream s(p_.seed, car, c.mission, 0);
    s.Next();  // the dwell
    c.target = free[static_cast<std::size_t>(s.Next() % free.size())];
    claim_[Index(c.target)] = car;
    BeginAttempt(car, s);
  }

  // Plans around other cars' claims, draws the attempt's script, asks the strategy.
  void BeginAttempt(int car, ScriptStream& s) {
    Car& c = C(car);
    PlanOptions avoid;  // every other car's start and target
    for (VertexId v : spots_) {
      const int owner = claim_[Index(v)];
      if (owner != kNobody && owner != car) avoid.avoid.insert(v);
    }
    auto path = PlanPath(lot_, c.at, c.target, avoid);
    if (!path.ok()) path = PlanPath(lot_, c.at, c.target);
    if (!path.ok()) throw std::runtime_error("fleet model: " + path.status().ToString());
    c.path = std::move(path).value();
    c.index = 0;
    c.obstruction_met = false;
    c.clear_s.clear();
    c.obstruction_s.clear();
    double solo = 0;
    for (std::size_t i = 0; i + 1 < c.path.size(); ++i) {
      c.clear_s.push_back(s.Uniform(p_.clear_min_s, p_.clear_max_s));
      c.obstruction_s.push_back(s.Chance(p_.obstruction_per_step)
                                    ? s.Uniform(p_.obstruction_min_s, p_.obstruction_max_s)
                                    : 0.0);
      solo += c.clear_s.back() + c.obstruction_s.back() +
              lot_.Distance(c.path[i], c.path[i + 1]) / p_.speed;
    }
    c.attempt_solo = solo;
    for (VertexId v : c.path) ++path_use_[Index(v)];
    c.phase = Phase::kWaitGrant;
    c.wait_since = now_;
    if (strategy_->Start(car, c.path)) Granted(car);
  }

  void Granted(int car) {
    Car& c = C(car);
    c.mission_wait += now_ - c.wait_since;
    Step(car);
  }

  void Step(int car) {
    Car& c = C(car);
    if (!c.obstruction_met && c.obstruction_s[c.index] > 0) {
      c.obstruction_met = true;
      c.phase = Phase::kObstructed;
      Push(now_ + c.obstruction_s[c.index], Kind::kStep, car);
      return;
    }
    c.phase = Phase::kWaitEnter;
    c.wait_since = now_;
    if (strategy_->Enter(car, c.path[c.index + 1])) Depart(car);
  }

  void Depart(int car) {
    Car& c = C(car);
    c.mission_wait += now_ - c.wait_since;
    c.phase = Phase::kDriving;
    const VertexId from = c.path[c.index], to = c.path[c.index + 1];
    const double cleared = now_ + c.clear_s[c.index];
    Push(cleared, Kind::kLeft, car, from);
    Push(cleared + lot_.Distance(from, to) / p_.speed, Kind::kArrive, car, to);
  }

  void Arrive(int car, VertexId vertex) {
    Car& c = C(car);
    ++c.index;
    c.at = vertex;
    c.obstruction_met = false;
    const bool target = c.index + 1 == c.path.size();
    strategy_->Arrived(car, vertex, target);
    if (!target) return Step(car);
    ++run_.missions;
    waits_.push_back(c.mission_wait);
    wait_sum_ += c.mission_wait;
    c.solo_total += c.mission_solo + c.attempt_solo;
    for (VertexId v : c.path) --path_use_[Index(v)];
    claim_[Index(c.start)] = kNobody;
    claim_[Index(c.target)] = car;
    c.start = c.target;
    if (++c.mission < p_.missions_per_car) {
      ScheduleMission(car);
    } else {
      c.phase = Phase::kDone;
      c.finished_at = now_;
      ++finished_;
    }
    std::vector<int> retry;
    retry.swap(waiting_for_spot_);
    for (int other : retry) StartMission(other);
  }

  void Tow(int car) {
    Car& c = C(car);
    if (c.phase != Phase::kWaitGrant && c.phase != Phase::kWaitEnter) return;  // already rescued
    ++run_.aborted;
    c.mission_wait += now_ - c.wait_since;
    strategy_->Abort(car);
    for (VertexId v : c.path) --path_use_[Index(v)];
    c.phase = Phase::kTowed;
    Push(now_ + p_.tow_s, Kind::kTowReturn, car);
  }

  void TowReturn(int car) {
    Car& c = C(car);
    c.mission_wait += p_.tow_s;  // time lost to the strategy's deadlock counts as waiting
    c.at = c.start;
    strategy_->Rejoin(car, c.start);
    ++c.attempt;
    ScriptStream s(p_.seed, car, c.mission, c.attempt);
    BeginAttempt(car, s);
  }

  const Lot& lot_;
  ScriptParams p_;
  std::unique_ptr<Strategy> strategy_;
  std::vector<Car> cars_;
  std::vector<VertexId> spots_;
  std::vector<int> claim_;     // by vertex index: the car whose start or target it is
  std::vector<int> path_use_;  // by vertex index: in-progress paths through it
  std::vector<int> waiting_for_spot_;
  std::priority_queue<Event, std::vector<Event>, std::greater<>> queue_;
  std::uint64_t seq_ = 0;
  double now_ = 0;
  int finished_ = 0;
  std::vector<double> waits_;
  double wait_sum_ = 0;
  FleetRun run_;
};

}  // namespace

int FleetCapacity(const Lot& lot) {
  int spots = 0;
  for (const Vertex& v : lot.vertices()) spots += v.role != Role::kNone ? 1 : 0;
  return spots / 2;
}

FleetRun SimulateFleet(const Lot& lot, int cars, const ScriptParams& script,
                       const StrategyFactory& make_strategy) {
  Sim sim(lot, cars, script, make_strategy);
  return sim.Run();
}

}  // namespace valet::bench
