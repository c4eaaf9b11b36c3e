// Failover with real processes (issue 17): valet-sim, valet-car processes
// given every server, and three valet-servers on one PostgreSQL database.
// Users drive cars onto drop-off; the manager sends each to parking or
// charging; the active server is SIGKILLed while cars drive, twice. A
// standby takes over from the database (grants, missions) and every car
// still comes to rest on a spot, with no contact and the audit log intact
// (TearDown's checks).
#include <set>

#include "tests/e2e/lot_harness.h"
#include "tests/support/pg_cluster.h"

namespace valet::testing {
namespace {

[[maybe_unused]] ::testing::Environment* const kPgCluster =
    ::testing::AddGlobalTestEnvironment(new PgClusterEnvironment);

class FailoverTest : public LotHarness {};

TEST_F(FailoverTest, CarsOnMissionsCarryOnWhenTheActiveIsKilled) {
  std::string why;
  PgCluster* cluster = PgClusterEnvironment::Get(&why);
  ASSERT_NE(cluster, nullptr) << why;
  const std::string uri = cluster->CreateDatabase(&why);
  ASSERT_FALSE(uri.empty()) << why;
  constexpr int kCars = 4;
  std::vector<std::array<double, 3>> spawn;
  for (int i = 0; i < kCars; ++i) spawn.push_back(OffLot(i));
  StartLot(spawn, {.dropoff = "auto", .db = uri, .standbys = 2, .lease_ms = "1000"});

  for (int i = 0; i < kCars; ++i) {
    const std::string car = "car-" + std::to_string(i);
    const auto [x, y, a] = OnVertex(1, 0.785);
    Place(i, x, y, a);  // the user drives onto drop-off
    StartCar(i, {car, i == 1 ? 0.2 : 0.8});
    // The next user drives on once this car has left drop-off.
    ASSERT_TRUE(CarEventually(car, [](const v1::CarInfo& c) {
      return c.vertex_id() != 1 && c.vertex_id() != 0;
    })) << car << " did not leave drop-off" << Logs();
    if (i == 1 || i == 3) {
      // Kill the active while the cars dispatched so far drive.
      std::chrono::milliseconds took{};
      FailOver(&took);
      std::cout << "[ failover ] after " << car << ": a standby served " << took.count()
                << " ms after the kill (lease 1000 ms)\n";
      EXPECT_LT(took.count(), 2000 * 4) << "far beyond the bound";
    }
  }
  // Every car comes to rest on a spot the manager sent it to.
  const std::set<int> spots = {2, 3, 5, 8, 9, 12, 13, 14, 15, 16};
  for (int i = 0; i < kCars; ++i) {
    const std::string car = "car-" + std::to_string(i);
    EXPECT_TRUE(CarEventually(car, [&](const v1::CarInfo& c) {
      return c.grant().grant_id() == 0 && spots.count(c.vertex_id()) == 1 &&
             c.state() != v1::CAR_LOST && c.holds_size() == 1;
    })) << car << " did not come to rest on a spot after the failovers" << Logs();
  }
}

}  // namespace
}  // namespace valet::testing
