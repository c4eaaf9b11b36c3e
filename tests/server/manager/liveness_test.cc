// Randomized liveness of the ledger and the parking manager together, in
// simulated time (rules.h R3–R5, docs/design.md invariants 4, 8, 9, 10).
// Each seed plays a lot-day: cars enter at drop-off and are sent to charging
// or parking, users ask for cars, an operator sends cars to random targets
// (booked and occupied ones included, and each other's spots), cancels
// waiting requests and blocks lanes for a while. After every step:
//   - no vertex is held twice, and every car stands somewhere;
//   - no freeze: a request that waits longer than a bound is reported as a
//     stall or deadlock, and one that waits longer than twice the bound was
//     excused (an operator block, or no free spot to make room in);
// and when the operator stops, every request and grant drains and every
// mission completes. Finally the audit log verifies, replay included (it
// checks fairness and target booking on its own).
//
// VALET_LIVENESS_SEEDS=N overrides the number of seeds per lot (for the
// extra cases — gen-1000 and the whole-path rule — only downwards).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>

#include "server/lot/lot_file.h"
#include "server/planner/planner.h"
#include "tests/server/ledger/follow_check.h"
#include "tests/server/manager/sim_fleet.h"
#include "tests/support/temp_dir.h"

namespace valet::manager_testing {
namespace {

struct LivenessCase {
  std::string lot;
  int seeds;
  int max_cars;
  int active_steps;
  bool pipelining = true;  // rules.h F1-F5; false: whole-path grants
  bool extra = false;      // VALET_LIVENESS_SEEDS lowers its count but never raises it
};

void PrintTo(const LivenessCase& c, std::ostream* os) {
  *os << c.lot << (c.pipelining ? " pipelined" : " whole-path");
}

Lot WithPipelining(const Lot& lot, bool pipelining) {
  Policy policy = lot.policy();
  policy.pipelining = pipelining;
  auto built = Lot::Build(lot.name(), lot.vertices(), policy);
  EXPECT_TRUE(built.ok()) << built.status().ToString();
  return std::move(built).value();
}

// The extra cases (gen-1000, whole-path) take at most their own count, so
// the sanitizer pass's VALET_LIVENESS_SEEDS=100 does not multiply their cost.
int Seeds(int fallback, bool at_most_fallback) {
  const char* env = std::getenv("VALET_LIVENESS_SEEDS");
  const int asked = env != nullptr && std::atoi(env) > 0 ? std::atoi(env) : fallback;
  return at_most_fallback ? std::min(asked, fallback) : asked;
}

// Refusals an operator's SendCar may meet; anything else is a bug.
bool ExpectedRefusal(const Status& s) {
  if (s.code() != Code::kFailedPrecondition) return false;
  const std::string& m = s.message();
  for (const char* phrase : {"is booked by", "is parked on", "is blocked by an operator",
                             "already has grant", "already waits", "already stands on",
                             "the lot grants no new paths"}) {
    if (m.find(phrase) != std::string::npos) return true;
  }
  return false;
}

class Day {
 public:
  Day(const Lot& lot, const std::string& db, std::uint32_t seed, int max_cars)
      : lot_(lot), fleet_(lot, db), rng_(seed), max_cars_(max_cars) {
    for (const Vertex& v : lot.vertices()) {
      if (v.role == Role::kNone) lanes_.push_back(v.id);
      if (v.role != Role::kNone && v.role != Role::kDropoff) targets_.push_back(v.id);
    }
    std::size_t longest = 0;
    for (VertexId a : lot.WithRole(Role::kDropoff)) {
      for (VertexId b : targets_) {
        auto p = PlanPath(lot, a, b);
        if (p.ok()) longest = std::max(longest, p->size());
      }
    }
    // A live request waits at most for the drives of the cars ahead of it
    // (rules.h R4), each at most a longest path; charging adds its ten steps.
    bound_ = static_cast<int>(max_cars * (longest + 2) + 20);
  }

  std::string Run(int active_steps) {
    for (int step = 0; step < active_steps; ++step) {
      Operate();
      fleet_.Step();
      if (auto bad = Check(step)) return *bad;
    }
    for (VertexId v : blocked_) (void)fleet_.ledger().Unblock(v, "day over");
    blocked_.clear();
    fleet_.manager().OnStall();  // unblocking may leave stalls behind parked cars
    int quiet = 0;
    for (int step = active_steps; step < active_steps + 6 * bound_ && quiet < 40; ++step) {
      const std::uint64_t before = fleet_.grants();
      fleet_.Step();
      if (auto bad = Check(step)) return *bad;
      const LedgerSnapshot snap = fleet_.ledger().Snapshot();
      quiet = snap.active_grants.empty() && snap.waiting.empty() && fleet_.grants() == before
                  ? quiet + 1 : 0;
    }
    return Drained();
  }

  std::string Verify() { return fleet_.VerifyLog(); }

  int blockage_reports() const { return reports_; }
  std::uint64_t handoffs() const { return fleet_.handoffs(); }
  std::uint64_t cuts() const { return fleet_.cuts(); }

 private:
  void Operate() {
    const LedgerSnapshot snap = fleet_.ledger().Snapshot();
    std::set<VertexId> held, booked;
    for (const HoldRecord& h : snap.holds) held.insert(h.vertex_id);
    for (const RequestRecord& r : snap.waiting) booked.insert(r.path.back());
    for (const GrantRecord& g : snap.active_grants) booked.insert(g.path.back());
    std::vector<std::string> cars;
    for (const auto& [id, car] : fleet_.cars()) cars.push_back(id);

    if (Chance(0.15) && static_cast<int>(cars.size()) < max_cars_) {
      for (VertexId v : lot_.WithRole(Role::kDropoff)) {
        if (held.count(v) || booked.count(v)) continue;
        const std::string id = "car-" + std::to_string(next_car_++);
        const double battery = std::uniform_real_distribution<double>(0.05, 1.0)(rng_);
        Status entered = fleet_.Enter(id, v, battery);
        Expect(entered.ok(), "enter " + id + ": " + entered.ToString());
        break;
      }
    }
    if (Chance(0.06)) {
      std::optional<std::string> who;
      if (!cars.empty() && Chance(0.5)) who = cars[Pick(cars.size())];
      (void)fleet_.manager().RequestPickup(who);  // refusals are the manager's to explain
    }
    if (Chance(0.12) && !cars.empty()) {
      const std::string& car = cars[Pick(cars.size())];
      const VertexId target = targets_[Pick(targets_.size())];
      Send(car, target);
    }
    if (Chance(0.04) && cars.size() >= 2) {
      // Two cars sent to each other's place.
      const std::string& a = cars[Pick(cars.size())];
      const std::string& b = cars[Pick(cars.size())];
      const auto va = Standing(snap, a), vb = Standing(snap, b);
      if (a != b && va && vb && lot_.Find(*va)->role != Role::kNone &&
          lot_.Find(*vb)->role != Role::kNone) {
        Send(a, *vb);
        Send(b, *va);
      }
    }
    if (Chance(0.04) && !snap.waiting.empty()) {
      // A car the operator drives gives up waiting (its ReservePath deadline
      // passed). The manager's own dispatches wait until granted.
      const RequestRecord& r = snap.waiting[Pick(snap.waiting.size())];
      const auto phase = fleet_.manager().PhaseOf(r.car_id);
      if (!phase || !OnTheWay(*phase)) (void)fleet_.Withdraw(r.car_id, "test: deadline");
    }
    if (Chance(0.02) && !lanes_.empty()) {
      const VertexId v = lanes_[Pick(lanes_.size())];
      if (!held.count(v) && fleet_.ledger().Block(v, "test: a lane closed").ok()) {
        blocked_.push_back(v);
        block_until_[v] = fleet_.now_ms() + 20'000;
      }
    }
    for (auto it = blocked_.begin(); it != blocked_.end();) {
      if (fleet_.now_ms() >= block_until_[*it]) {
        Status unblocked = fleet_.ledger().Unblock(*it, "test: lane open again");
        Expect(unblocked.ok(), "unblock: " + unblocked.ToString());
        it = blocked_.erase(it);
        fleet_.manager().OnStall();
      } else {
        ++it;
      }
    }
  }

  void Send(const std::string& car, VertexId target) {
    Status sent = fleet_.Dispatch(car, target, "test: operator");
    if (sent.ok()) {
      fleet_.manager().OnOperatorDispatch(car, target);
    } else {
      Expect(ExpectedRefusal(sent) || sent.code() == Code::kNotFound,
             "SendCar " + car + " -> " + std::to_string(target) + ": " + sent.ToString());
    }
  }

  static std::optional<VertexId> Standing(const LedgerSnapshot& snap, const std::string& car) {
    for (const HoldRecord& h : snap.holds) {
      if (h.holder == car && h.kind == HoldKind::kOccupied) return h.vertex_id;
    }
    return std::nullopt;
  }

  bool FreeParking(const LedgerSnapshot& snap, const std::vector<VertexId>& path) const {
    std::set<VertexId> taken(path.begin(), path.end());
    for (const HoldRecord& h : snap.holds) taken.insert(h.vertex_id);
    for (const RequestRecord& r : snap.waiting) taken.insert(r.path.back());
    for (const GrantRecord& g : snap.active_grants) taken.insert(g.path.back());
    for (VertexId v : lot_.WithRole(Role::kParking)) {
      if (!taken.count(v)) return true;
    }
    return false;
  }

  std::optional<std::string> Check(int step) {
    reports_ += fleet_.TakeBlockageReports();
    if (!failure_.empty()) return failure_;
    const LedgerSnapshot snap = fleet_.ledger().Snapshot();
    std::set<VertexId> seen;
    for (const HoldRecord& h : snap.holds) {
      if (!seen.insert(h.vertex_id).second) return "vertex held twice: " + std::to_string(h.vertex_id);
    }
    for (const auto& [id, car] : fleet_.cars()) {
      if (!Standing(snap, id)) return id + " stands nowhere at step " + std::to_string(step);
    }
    // Followers only behind cars leaving their vertices, follow edges only
    // to earlier grants, no wait-for cycle through one (rules.h F1-F5).
    if (auto wrong = testing::CheckFollowGraph(snap)) {
      return "at step " + std::to_string(step) + ": " + *wrong;
    }
    // The writer decides from its indexes (which grant a car has, who
    // queues where): one that drifts from the records is a wrong decision.
    if (std::string drift = fleet_.ledger().View()->state.CheckIndexes(); !drift.empty()) {
      return "at step " + std::to_string(step) + ": ledger indexes: " + drift;
    }
    std::set<std::string> in_cycle;
    for (const auto& cycle : snap.deadlocks) in_cycle.insert(cycle.begin(), cycle.end());
    std::map<RequestId, int> since;
    for (const RequestRecord& r : snap.waiting) {
      auto it = waiting_since_.find(r.request_id);
      const int from = it == waiting_since_.end() ? step : it->second;
      since[r.request_id] = from;
      bool stalled = in_cycle.count(r.car_id) > 0;
      for (const Stall& s : snap.stalls) {
        if (s.request_id != r.request_id) continue;
        stalled = true;
        if (s.blocker == kOperatorHolder) excused_.insert(r.request_id);
      }
      if (stalled && !FreeParking(snap, r.path)) excused_.insert(r.request_id);
      const int waited = step - from;
      const std::string what = "request " + std::to_string(r.request_id) + " of " + r.car_id +
                               " (" + FormatPath(r.path) + ") waited " + std::to_string(waited) +
                               " steps, bound " + std::to_string(bound_);
      auto why = snap.waiting_for.find(r.request_id);
      const std::string blocked = why == snap.waiting_for.end() ? "" : why->second;
      if (waited > bound_ && !stalled) {
        return what + ", neither granted nor reported as a stall or deadlock; waits for: " + blocked;
      }
      if (waited > 2 * bound_ && excused_.count(r.request_id) == 0) {
        return what + ", reported but not resolved although a parking spot was free; waits for: " +
               blocked;
      }
    }
    waiting_since_ = std::move(since);
    return std::nullopt;
  }

  std::string Drained() {
    const LedgerSnapshot snap = fleet_.ledger().Snapshot();
    std::string out;
    for (const RequestRecord& r : snap.waiting) {
      out += "request " + std::to_string(r.request_id) + " of " + r.car_id + " still waits (" +
             snap.waiting_for.at(r.request_id) + ")";
      for (const Stall& s : snap.stalls) {
        if (s.request_id != r.request_id) continue;
        const auto phase = fleet_.manager().PhaseOf(s.blocker);
        out += "; stalled: " + s.Describe() + "; blocker phase " +
               (phase ? std::string(PhaseName(*phase)) : std::string("unknown"));
      }
      out += "\n";
    }
    for (const GrantRecord& g : snap.active_grants) {
      out += "grant " + std::to_string(g.grant_id) + " of " + g.car_id + " never finished\n";
    }
    for (const auto& [id, car] : fleet_.cars()) {
      const auto phase = fleet_.manager().PhaseOf(id);
      if (phase && OnTheWay(*phase)) {
        out += id + " still " + std::string(PhaseName(*phase)) + "\n";
      }
    }
    return out;
  }

  void Expect(bool ok, const std::string& what) {
    if (!ok && failure_.empty()) failure_ = what;
  }
  std::size_t Pick(std::size_t n) {
    return std::uniform_int_distribution<std::size_t>(0, n - 1)(rng_);
  }
  bool Chance(double p) { return std::bernoulli_distribution(p)(rng_); }

  const Lot& lot_;
  SimFleet fleet_;
  std::mt19937 rng_;
  int max_cars_;
  int bound_ = 0;
  int next_car_ = 0;
  int reports_ = 0;
  std::vector<VertexId> lanes_, targets_, blocked_;
  std::map<VertexId, std::int64_t> block_until_;
  std::map<RequestId, int> waiting_since_;
  std::set<RequestId> excused_;
  std::string failure_;
};

class LivenessTest : public ::testing::TestWithParam<LivenessCase> {};

TEST_P(LivenessTest, EveryLotDayKeepsMovingAndDrains) {
  const LivenessCase& c = GetParam();
  auto loaded = LoadLotFile(std::string(VALET_SOURCE_DIR) + "/lots/" + c.lot + ".toml");
  ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
  const std::optional<Lot> lot = WithPipelining(*loaded, c.pipelining);
  const int seeds = Seeds(c.seeds, c.extra);
  int reports = 0;
  std::uint64_t handoffs = 0, cuts = 0;
  // In memory-backed /dev/shm where there is one: the rules are under test
  // here, not the disk, and thousands of lot-days should not wait on fsync.
  const bool shm = std::filesystem::is_directory("/dev/shm");
  for (int seed = 1; seed <= seeds; ++seed) {
    testing::TempDir dir(shm ? std::filesystem::path("/dev/shm") : std::filesystem::path());
    Day day(*lot, (dir.path() / "ledger.db").string(), static_cast<std::uint32_t>(seed),
            c.max_cars);
    const std::string failure = day.Run(c.active_steps);
    ASSERT_EQ(failure, "") << c.lot << " seed " << seed;
    const std::string audit = day.Verify();
    ASSERT_EQ(audit, "") << c.lot << " seed " << seed;
    reports += day.blockage_reports();
    handoffs += day.handoffs();
    cuts += day.cuts();
  }
  // Pipelined days must pipeline: cars followed each other, vertex by vertex.
  if (c.pipelining) {
    EXPECT_GT(handoffs, 0u);
  }
  // The workload is built to make stalls (lanes blocked, spots taken): a
  // checker that never saw one would prove nothing about resolving them.
  EXPECT_GT(reports, 0);
  std::printf("%s%s: %d seeds, %d stall/deadlock reports, %llu hand-overs, %llu cuts\n",
              c.lot.c_str(), c.pipelining ? " pipelined" : " whole-path", seeds, reports,
              static_cast<unsigned long long>(handoffs), static_cast<unsigned long long>(cuts));
}

INSTANTIATE_TEST_SUITE_P(Lots, LivenessTest,
                         ::testing::Values(LivenessCase{"seed-16", 1000, 8, 240},
                                           LivenessCase{"gen-200", 100, 20, 300},
                                           LivenessCase{"gen-1000", 10, 30, 300, true, true},
                                           LivenessCase{"seed-16", 200, 8, 240, false, true},
                                           LivenessCase{"gen-200", 20, 20, 300, false, true}),
                         [](const auto& test) {
                           std::string name =
                               test.param.lot + (test.param.pipelining ? "" : "_whole_path");
                           for (char& ch : name) ch = ch == '-' ? '_' : ch;
                           return name;
                         });

}  // namespace
}  // namespace valet::manager_testing
