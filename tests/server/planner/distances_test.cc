#include "server/planner/distances.h"

#include <gtest/gtest.h>

#include <cmath>

#include "server/lot/generator.h"
#include "server/lot/lot_file.h"
#include "server/planner/planner.h"
#include "tests/server/lot/seed_lot.h"

namespace valet {
namespace {

// Every entry is the length of the path PlanPath finds with the same vertices
// avoided: the one search agrees with a search per start.
void ExpectAgreesWithPlanPath(const Lot& lot, VertexId to,
                              const std::unordered_set<VertexId>& impassable) {
  const std::vector<double> d = DistancesTo(lot, to, impassable);
  ASSERT_EQ(d.size(), lot.vertices().size());
  for (const Vertex& v : lot.vertices()) {
    PlanOptions options;
    options.avoid = impassable;
    options.avoid.erase(to);
    const double got = d[lot.IndexOf(v.id)];
    if (v.id == to) {
      EXPECT_EQ(got, 0.0);
      continue;
    }
    // PlanPath refuses role-less targets; every target here has a role.
    auto path = PlanPath(lot, v.id, to, options);
    if (!path.ok()) {
      EXPECT_EQ(got, kNoRoute) << "from " << v.id << " to " << to;
    } else {
      EXPECT_NEAR(got, PathLength(lot, *path), 1e-9) << "from " << v.id << " to " << to;
    }
  }
}

TEST(DistancesTo, MatchesPlanPathFromEveryVertexOfSeed16) {
  auto lot = LoadLotFile(lot_testing::LotsDir() / "seed-16.toml");
  ASSERT_TRUE(lot.ok()) << lot.status().ToString();
  for (VertexId to : lot->WithRole(Role::kPickup)) ExpectAgreesWithPlanPath(*lot, to, {});
  for (VertexId to : lot->WithRole(Role::kParking)) ExpectAgreesWithPlanPath(*lot, to, {});
}

TEST(DistancesTo, StandsOnButNeverPassesThroughImpassableVertices) {
  const Lot lot = GenerateLot({.target_vertices = 200, .seed = 3});
  const VertexId to = lot.WithRole(Role::kPickup).front();
  // Every fifth vertex taken: some starts are cut off, some go round.
  std::unordered_set<VertexId> taken;
  for (const Vertex& v : lot.vertices()) {
    if (v.id % 5 == 0 && v.id != to) taken.insert(v.id);
  }
  ExpectAgreesWithPlanPath(lot, to, taken);
  const std::vector<double> d = DistancesTo(lot, to, taken);
  std::size_t cut_off = 0;
  for (double x : d) cut_off += x == kNoRoute ? 1 : 0;
  EXPECT_GT(cut_off, 0u) << "the test should make some vertices unreachable";
}

TEST(DistancesTo, FollowsOneWayLanesInTheirDirection) {
  Policy policy;
  policy.one_way_lanes = true;
  // 1 -> 2 -> 3, and 3 -> 1: from 2 to 1 goes round through 3.
  auto lot = Lot::Build("ring", {{1, {0, 0}, Role::kParking, {2}},
                                 {2, {10, 0}, Role::kNone, {3}},
                                 {3, {10, 10}, Role::kNone, {1}}},
                        policy);
  ASSERT_TRUE(lot.ok()) << lot.status().ToString();
  const std::vector<double> d = DistancesTo(*lot, 1);
  EXPECT_NEAR(d[lot->IndexOf(3)], std::hypot(10, 10), 1e-9);
  EXPECT_NEAR(d[lot->IndexOf(2)], 10 + std::hypot(10, 10), 1e-9);
}

}  // namespace
}  // namespace valet
