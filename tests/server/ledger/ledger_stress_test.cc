// Randomized concurrent stress: 8 threads driving 8 or 16 model cars through the
// ledger while an operator blocks and unblocks vertices. Afterwards the audit
// log, replayed from empty by an independent checker, must reproduce the
// holds table exactly, with no vertex ever given to two holders, no waiter
// holding anything, no waiter overtaken, and every car holding what its
// model says. Each lot runs on both backends: SQLite and PostgreSQL.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "tests/server/ledger/car_driver.h"
#include "tests/server/ledger/follow_check.h"
#include "tests/server/ledger/view_check.h"
#include "tests/support/store_backends.h"

namespace valet {
namespace {

[[maybe_unused]] ::testing::Environment* const kPgCluster =
    ::testing::AddGlobalTestEnvironment(new testing::PgClusterEnvironment);

struct StressCase {
  std::string lot;
  int cars_per_thread;  // seed-16 has 12 role vertices: 8 cars crowd it
  int steps_per_car;
  bool postgres = false;
  bool pipelining = true;  // rules.h F1-F5; false: whole-path grants
};

void PrintTo(const StressCase& c, std::ostream* os) {
  *os << c.lot << (c.postgres ? " on postgresql" : " on sqlite")
      << (c.pipelining ? " pipelined" : " whole-path");
}

class LedgerStressTest : public ::testing::TestWithParam<StressCase> {};

TEST_P(LedgerStressTest, ConcurrentRandomOperationsKeepEveryInvariant) {
  std::optional<testing::PgBackend> pg;
  if (GetParam().postgres) {
    pg.emplace();
    std::string why;
    ASSERT_TRUE(pg->ready(&why)) << why;
  }
  testing::LedgerFixture fx(GetParam().lot, 64, pg ? pg->spec() : "", GetParam().pipelining);
  constexpr int kThreads = 8;
  const int kCarsPerThread = GetParam().cars_per_thread;
  std::vector<VertexId> starts;
  for (const Vertex& v : fx.lot().vertices()) {
    if (v.role != Role::kNone) starts.push_back(v.id);
  }
  ASSERT_GE(starts.size(), static_cast<std::size_t>(kThreads * kCarsPerThread));

  std::vector<std::unique_ptr<testing::CarDriver>> cars;
  for (int i = 0; i < kThreads * kCarsPerThread; ++i) {
    cars.push_back(std::make_unique<testing::CarDriver>(fx.ledger(), fx.heard(),
                                                        "car-" + std::to_string(i), 1000 + i));
    ASSERT_EQ(cars.back()->Start(starts[static_cast<std::size_t>(i)]), std::nullopt);
  }

  std::atomic<int> operations{0};
  std::atomic<bool> stop_operator{false};
  std::vector<std::string> failures[kThreads];
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (int step = 0; step < GetParam().steps_per_car; ++step) {
        for (int c = 0; c < kCarsPerThread; ++c) {
          auto& car = *cars[static_cast<std::size_t>(t * kCarsPerThread + c)];
          if (auto failure = car.Step(nullptr)) failures[t].push_back(*failure);
          ++operations;
          // After every operation: claims only behind cars leaving their
          // vertices, follow edges only to earlier grants, no cycle through one.
          if (auto wrong = testing::CheckFollowGraph(fx.ledger().Snapshot())) {
            failures[t].push_back("after a step of " + car.car() + ": " + *wrong);
          }
          // The indexes the writer decides from match its records.
          if (std::string drift = fx.ledger().View()->state.CheckIndexes(); !drift.empty()) {
            failures[t].push_back("after a step of " + car.car() + ": ledger indexes: " + drift);
          }
        }
      }
    });
  }
  std::thread operator_thread([&] {
    std::mt19937 rng(7);
    std::vector<VertexId> blocked;
    while (!stop_operator) {
      const auto& vs = fx.lot().vertices();
      const VertexId v = vs[std::uniform_int_distribution<std::size_t>(0, vs.size() - 1)(rng)].id;
      Status s = fx.ledger().Block(v, "stress");
      if (s.ok()) blocked.push_back(v);
      if (blocked.size() > 2) {
        ASSERT_TRUE(fx.ledger().Unblock(blocked.front(), "stress").ok());
        blocked.erase(blocked.begin());
      }
      std::this_thread::yield();
    }
    for (VertexId v : blocked) ASSERT_TRUE(fx.ledger().Unblock(v, "stress").ok());
  });
  for (auto& th : threads) th.join();
  stop_operator = true;
  operator_thread.join();
  for (const auto& list : failures) {
    for (const auto& f : list) ADD_FAILURE() << f;
  }
  EXPECT_GE(operations.load(), 2000);

  const LedgerSnapshot snap = fx.ledger().Snapshot();  // every announcement made by now
  for (auto& car : cars) car->Sync();
  if (auto wrong = testing::CheckFollowGraph(snap)) ADD_FAILURE() << *wrong;
  if (!GetParam().postgres) {  // a second PostgreSQL store would take the lease
    EXPECT_EQ(testing::ViewDiffersFromStore(fx.ledger().View()->state, fx.db_path()), "");
    // Every write goes by key: a scan would cost more as the history grows.
    EXPECT_EQ(fx.full_scan_steps(), 0);
  }
  std::map<std::string, std::set<VertexId>> actual;
  for (const HoldRecord& h : snap.holds) actual[h.holder].insert(h.vertex_id);
  for (const auto& car : cars) {
    EXPECT_EQ(actual[car->car()], car->ExpectedHolds()) << car->Describe();
  }
  const LedgerStats stats = fx.ledger().Stats();
  std::cout << "[ stress ] " << GetParam().lot << (pg ? " (postgresql)" : " (sqlite)") << ": "
            << operations.load() << " car steps, " << stats.tasks << " ledger tasks in "
            << stats.commits << " commits, " << snap.last_seq << " audit rows, "
            << fx.heard().handoffs().size() << " hand-overs, " << fx.heard().cuts().size()
            << " cuts\n";
  fx.Close();
  fx.ExpectAuditConsistent();
}

INSTANTIATE_TEST_SUITE_P(Lots, LedgerStressTest,
                         ::testing::Values(StressCase{"seed-16", 1, 300, false},
                                           StressCase{"gen-1000", 2, 150, false},
                                           StressCase{"seed-16", 1, 300, true},
                                           StressCase{"gen-1000", 2, 150, true},
                                           StressCase{"seed-16", 1, 300, false, false},
                                           StressCase{"gen-1000", 2, 150, false, false}),
                         [](const auto& param_info) {
                           std::string name = param_info.param.lot +
                                              (param_info.param.pipelining ? "" : "_whole_path");
                           std::replace(name.begin(), name.end(), '-', '_');
                           return name + (param_info.param.postgres ? "_postgresql" : "");
                         });

}  // namespace
}  // namespace valet
