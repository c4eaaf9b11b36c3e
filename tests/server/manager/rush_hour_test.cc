// Randomized: the manager's events alone keep the pick-up queue moving
// (issue 34). The real ledger and the real manager in simulated time
// (SimFleet), with the periodic check OFF (sweep_ms = 0), so nothing but the
// events the manager hears can serve a request. Each seed fills the lot,
// then an operator blocks and unblocks random role vertices — pick-up,
// drop-off, charging and parking — while users ask for their own car or any
// car. Once the operator stops (every block lifted), every queued pick-up
// must be handed over within a bound, and the audit verifies.
//
// A manager that missed an event (the unblock of a pick-up vertex, say)
// leaves a request queued with a free pick-up vertex and a ready car, and
// nothing else moving: the bound catches it.
//
// VALET_RUSH_SEEDS=N overrides the number of seeds per lot.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <random>

#include "server/lot/lot_file.h"
#include "server/planner/planner.h"
#include "tests/server/manager/sim_fleet.h"
#include "tests/support/temp_dir.h"

namespace valet::manager_testing {
namespace {

struct RushCase {
  std::string lot;
  int seeds;
  int cars;
  PickupPolicy policy;
};

void PrintTo(const RushCase& c, std::ostream* os) { *os << c.lot; }

class RushDay {
 public:
  RushDay(const Lot& lot, const std::string& db, std::uint32_t seed, int cars,
          PickupPolicy policy)
      : lot_(lot), fleet_(lot, db, Options(policy)), rng_(seed), cars_(cars) {
    for (Role role : {Role::kPickup, Role::kDropoff, Role::kCharging, Role::kParking}) {
      if (!lot.WithRole(role).empty()) roles_.push_back(lot.WithRole(role));
    }
    std::size_t longest = 0;
    for (VertexId a : lot.WithRole(Role::kParking)) {
      for (VertexId b : lot.WithRole(Role::kPickup)) {
        auto p = PlanPath(lot, a, b);
        if (p.ok()) longest = std::max(longest, p->size());
      }
    }
    // Every request waits at most for the cars ahead of it to be handed
    // over (a drive and a step each, behind at most every other car), and
    // for its own car to finish charging (ten steps).
    bound_ = static_cast<int>(cars * (longest + 3) + 20);
  }

  std::string Run() {
    // Morning: the cars come in (auto drop-off) while nothing is blocked.
    for (int step = 0; step < 40 * cars_ && entered_ < cars_; ++step) {
      Arrive();
      fleet_.Step();
    }
    // The rush, with an operator at work.
    for (int step = 0; step < 200; ++step) {
      Interfere();
      Ask();
      fleet_.Step();
      if (!failure_.empty()) return failure_;
    }
    // The operator stops: every block lifted, and the manager hears only
    // what the ledger's rows and the cars tell it.
    for (VertexId v : blocked_) {
      Status s = fleet_.ledger().Unblock(v, "test: the operator is done");
      if (!s.ok()) return "unblock " + std::to_string(v) + ": " + s.ToString();
    }
    blocked_.clear();
    fleet_.DeliverReports();
    const std::size_t queued = fleet_.manager().pickups().requests().size();
    for (int step = 0; step < bound_; ++step) {
      if (fleet_.manager().pickups().empty() && InFlight() == 0) return failure_;
      fleet_.Step();
    }
    std::string out = std::to_string(fleet_.manager().pickups().requests().size()) + " of " +
                      std::to_string(queued) + " pick-ups still queued and " +
                      std::to_string(InFlight()) + " not handed over after " +
                      std::to_string(bound_) + " steps:";
    for (const PickupRequest& r : fleet_.manager().pickups().requests()) {
      out += " #" + std::to_string(r.id) + "(" + r.car_id.value_or("any") + ")";
    }
    for (const auto& [id, car] : fleet_.cars()) {
      const auto phase = fleet_.manager().PhaseOf(id);
      out += " " + id + "=" + (phase ? std::string(PhaseName(*phase)) : "?");
    }
    return out;
  }

  std::string Verify() { return fleet_.VerifyLog(); }

  int blocks() const { return blocks_; }
  int pickup_blocks() const { return pickup_blocks_; }
  int asked() const { return asked_; }
  std::uint64_t sweeps() { return fleet_.manager().sweep_dispatches(); }

 private:
  static ManagerOptions Options(PickupPolicy policy) {
    ManagerOptions options;
    options.pickup_policy = policy;
    options.sweep_ms = 0;  // the events alone
    return options;
  }

  // Cars on their way to pick-up or handed over, not yet gone.
  int InFlight() {
    int n = 0;
    for (const auto& [id, car] : fleet_.cars()) {
      const auto phase = fleet_.manager().PhaseOf(id);
      if (phase == Phase::kToPickup || phase == Phase::kHandedOver) ++n;
    }
    return n;
  }

  void Arrive() {
    const LedgerSnapshot snap = fleet_.ledger().Snapshot();
    std::set<VertexId> taken;
    for (const HoldRecord& h : snap.holds) taken.insert(h.vertex_id);
    for (VertexId v : lot_.WithRole(Role::kDropoff)) {
      if (taken.count(v) != 0) continue;
      const std::string id = "car-" + std::to_string(entered_++);
      const double battery = std::uniform_real_distribution<double>(0.1, 1.0)(rng_);
      Status s = fleet_.Enter(id, v, battery);
      if (!s.ok() && failure_.empty()) failure_ = "enter " + id + ": " + s.ToString();
      return;
    }
  }

  void Interfere() {
    if (Chance(0.1)) {
      // A role first, then one of its vertices: a lot of 120 spots and one
      // pick-up vertex still sees its pick-up closed.
      const std::vector<VertexId>& of = roles_[Pick(roles_.size())];
      const VertexId v = of[Pick(of.size())];
      // Refused when someone holds it: that is the operator's problem, not a bug.
      if (fleet_.ledger().Block(v, "test: closed for a while").ok()) {
        blocked_.push_back(v);
        until_[v] = fleet_.now_ms() + 1000 * static_cast<std::int64_t>(5 + Pick(30));
        ++blocks_;
        if (lot_.Find(v)->role == Role::kPickup) ++pickup_blocks_;
      }
    }
    for (auto it = blocked_.begin(); it != blocked_.end();) {
      if (fleet_.now_ms() < until_[*it]) {
        ++it;
        continue;
      }
      Status s = fleet_.ledger().Unblock(*it, "test: open again");
      if (!s.ok() && failure_.empty()) failure_ = "unblock: " + s.ToString();
      it = blocked_.erase(it);
    }
  }

  // A user asks, named or any, but never for more cars than can be handed
  // over: each request can be served once the operator stops.
  void Ask() {
    if (!Chance(0.08)) return;
    std::vector<std::string> free;
    for (const auto& [id, car] : fleet_.cars()) {
      const auto phase = fleet_.manager().PhaseOf(id);
      if (!phase || *phase == Phase::kToPickup || *phase == Phase::kHandedOver) continue;
      if (fleet_.manager().pickups().Names(id)) continue;
      free.push_back(id);
    }
    std::size_t any = 0;
    for (const PickupRequest& r : fleet_.manager().pickups().requests()) any += r.car_id ? 0 : 1;
    if (free.size() <= any) return;
    std::optional<std::string> who;
    if (Chance(0.5)) who = free[Pick(free.size())];
    auto asked = fleet_.manager().RequestPickup(who);
    if (!asked.ok() && failure_.empty()) {
      failure_ = "RequestPickup(" + who.value_or("any") + "): " + asked.status().ToString();
    }
    ++asked_;
  }

  std::size_t Pick(std::size_t n) {
    return std::uniform_int_distribution<std::size_t>(0, n - 1)(rng_);
  }
  bool Chance(double p) { return std::bernoulli_distribution(p)(rng_); }

  const Lot& lot_;
  SimFleet fleet_;
  std::mt19937 rng_;
  int cars_;
  int entered_ = 0;
  int bound_ = 0;
  int blocks_ = 0;
  int pickup_blocks_ = 0;
  int asked_ = 0;
  std::vector<std::vector<VertexId>> roles_;
  std::vector<VertexId> blocked_;
  std::map<VertexId, std::int64_t> until_;
  std::string failure_;
};

int Seeds(int fallback) {
  const char* env = std::getenv("VALET_RUSH_SEEDS");
  return env != nullptr && std::atoi(env) > 0 ? std::atoi(env) : fallback;
}

class RushHourTest : public ::testing::TestWithParam<RushCase> {};

TEST_P(RushHourTest, EveryQueuedPickUpIsServedOnceTheOperatorStops) {
  const RushCase& c = GetParam();
  auto lot = LoadLotFile(std::string(VALET_SOURCE_DIR) + "/lots/" + c.lot + ".toml");
  ASSERT_TRUE(lot.ok()) << lot.status().ToString();
  const bool shm = std::filesystem::is_directory("/dev/shm");
  int blocks = 0, pickup_blocks = 0, asked = 0;
  for (int seed = 1; seed <= Seeds(c.seeds); ++seed) {
    testing::TempDir dir(shm ? std::filesystem::path("/dev/shm") : std::filesystem::path());
    RushDay day(*lot, (dir.path() / "ledger.db").string(), static_cast<std::uint32_t>(seed),
                c.cars, c.policy);
    ASSERT_EQ(day.Run(), "") << c.lot << " seed " << seed;
    ASSERT_EQ(day.Verify(), "") << c.lot << " seed " << seed;
    EXPECT_EQ(day.sweeps(), 0u) << "the periodic check is off";
    blocks += day.blocks();
    pickup_blocks += day.pickup_blocks();
    asked += day.asked();
  }
  // The workload must do what it is for: close pick-up vertices under queued users.
  EXPECT_GT(pickup_blocks, 0);
  EXPECT_GT(asked, 0);
  std::printf("%s: %d seeds, %d blocks (%d of a pick-up vertex), %d pick-ups asked\n",
              c.lot.c_str(), Seeds(c.seeds), blocks, pickup_blocks, asked);
}

INSTANTIATE_TEST_SUITE_P(Lots, RushHourTest,
                         ::testing::Values(RushCase{"seed-16", 200, 6, PickupPolicy::kNearest},
                                           RushCase{"seed-16", 50, 6, PickupPolicy::kBaseline},
                                           RushCase{"gen-200", 20, 20, PickupPolicy::kNearest}),
                         [](const auto& test) {
                           std::string name =
                               test.param.lot + (test.param.policy == PickupPolicy::kBaseline
                                                     ? "_baseline"
                                                     : "_nearest");
                           for (char& ch : name) ch = ch == '-' ? '_' : ch;
                           return name;
                         });

}  // namespace
}  // namespace valet::manager_testing
