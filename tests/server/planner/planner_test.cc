#include "server/planner/planner.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "server/lot/generator.h"
#include "server/lot/lot_file.h"
#include "tests/server/lot/seed_lot.h"

namespace valet {
namespace {

using ::testing::HasSubstr;

Lot Seed16() {
  Result<Lot> lot = LoadLotFile(lot_testing::LotsDir() / "seed-16.toml");
  EXPECT_TRUE(lot.ok()) << lot.status().ToString();
  return std::move(lot).value();
}

// Plain Dijkstra over a std::set, the slow obvious way, to check A*'s lengths.
double ReferenceDistance(const Lot& lot, VertexId from, VertexId to) {
  std::vector<double> best(lot.vertices().size(), std::numeric_limits<double>::infinity());
  std::set<std::pair<double, VertexId>> open{{0.0, from}};
  best[lot.IndexOf(from)] = 0;
  while (!open.empty()) {
    const auto [d, id] = *open.begin();
    open.erase(open.begin());
    if (id == to) return d;
    for (VertexId n : lot.Find(id)->neighbours) {
      const double through = d + lot.Distance(id, n);
      double& known = best[lot.IndexOf(n)];
      if (through < known) {
        open.erase({known, n});
        known = through;
        open.insert({through, n});
      }
    }
  }
  return std::numeric_limits<double>::infinity();
}

void ExpectWalkable(const Lot& lot, const std::vector<VertexId>& path) {
  for (std::size_t i = 1; i < path.size(); ++i) EXPECT_TRUE(lot.Adjacent(path[i - 1], path[i])) << i;
}

TEST(PlanPath, Seed16OneToSixteenGoesVia6_10_11) {
  const Lot lot = Seed16();
  Result<std::vector<VertexId>> path = PlanPath(lot, 1, 16);
  ASSERT_TRUE(path.ok()) << path.status().ToString();
  EXPECT_EQ(*path, (std::vector<VertexId>{1, 6, 10, 11, 16}));
  EXPECT_DOUBLE_EQ(PathLength(lot, *path), 2 * std::sqrt(800.0) + 40.0);
}

TEST(PlanPath, Seed16TakesTheDiagonalRatherThanTheDetourAroundTheTriangle) {
  const Lot lot = Seed16();
  // 7 → 10 directly (28.3) beats 7 → 6 → 10 (40).
  Result<std::vector<VertexId>> path = PlanPath(lot, 3, 13);
  ASSERT_TRUE(path.ok()) << path.status().ToString();
  EXPECT_EQ(*path, (std::vector<VertexId>{3, 7, 10, 13}));
}

TEST(PlanPath, Seed16AvoidanceTakesTheDetour) {
  const Lot lot = Seed16();
  PlanOptions options;
  options.avoid = {6};
  Result<std::vector<VertexId>> path = PlanPath(lot, 13, 8, options);
  ASSERT_TRUE(path.ok()) << path.status().ToString();
  EXPECT_EQ(*path, (std::vector<VertexId>{13, 10, 7, 8}));
}

TEST(PlanPath, FromEqualsToIsThatVertexAlone) {
  Result<std::vector<VertexId>> path = PlanPath(Seed16(), 5, 5);
  ASSERT_TRUE(path.ok()) << path.status().ToString();
  EXPECT_EQ(*path, std::vector<VertexId>{5});
}

TEST(PlanPath, StartInAvoidSetIsIgnored) {
  PlanOptions options;
  options.avoid = {1};
  Result<std::vector<VertexId>> path = PlanPath(Seed16(), 1, 2, options);
  ASSERT_TRUE(path.ok()) << path.status().ToString();
  EXPECT_EQ(*path, (std::vector<VertexId>{1, 6, 2}));
}

TEST(PlanPath, UnknownVertexIsNotFound) {
  const Lot lot = Seed16();
  Result<std::vector<VertexId>> from = PlanPath(lot, 99, 1);
  EXPECT_EQ(from.status().code(), Code::kNotFound);
  EXPECT_THAT(from.status().message(), HasSubstr("unknown start vertex 99"));
  Result<std::vector<VertexId>> to = PlanPath(lot, 1, 0);
  EXPECT_EQ(to.status().code(), Code::kNotFound);
  EXPECT_THAT(to.status().message(), HasSubstr("unknown target vertex 0"));
}

TEST(PlanPath, TargetWithoutRoleIsInvalidArgument) {
  Result<std::vector<VertexId>> path = PlanPath(Seed16(), 1, 7);
  EXPECT_EQ(path.status().code(), Code::kInvalidArgument);
  EXPECT_THAT(path.status().message(),
              HasSubstr("vertex 7 is an intersection; targets must be dropoff/pickup/charging/parking"));
}

TEST(PlanPath, BlockedByAvoidanceSaysSo) {
  PlanOptions options;
  options.avoid = {10};
  Result<std::vector<VertexId>> path = PlanPath(Seed16(), 1, 16, options);
  EXPECT_EQ(path.status().code(), Code::kFailedPrecondition);
  EXPECT_THAT(path.status().message(), HasSubstr("no path from 1 to 16 avoiding 1 vertices (there is one without avoidance)"));
}

TEST(PlanPath, AvoidedTargetHasNoPath) {
  PlanOptions options;
  options.avoid = {16};
  Result<std::vector<VertexId>> path = PlanPath(Seed16(), 1, 16, options);
  EXPECT_EQ(path.status().code(), Code::kFailedPrecondition);
  EXPECT_THAT(path.status().message(), HasSubstr("the target is among the 1 avoided vertices"));
}

TEST(PlanPath, DisconnectedTargetHasNoPathEvenWithoutAvoidance) {
  Result<Lot> lot = Lot::Build("split",
                               {Vertex{1, {0, 0}, Role::kDropoff, {2}}, Vertex{2, {1, 0}, Role::kPickup, {1}},
                                Vertex{3, {5, 5}, Role::kParking, {}}},
                               Policy{});
  ASSERT_TRUE(lot.ok()) << lot.status().ToString();
  Result<std::vector<VertexId>> path = PlanPath(*lot, 1, 3);
  EXPECT_EQ(path.status().code(), Code::kFailedPrecondition);
  EXPECT_THAT(path.status().message(), HasSubstr("no path from 1 to 3 even without avoidance"));
}

TEST(PlanPath, FollowsOneWayLanesOnlyForwards) {
  Policy policy;
  policy.one_way_lanes = true;
  Result<Lot> lot = Lot::Build("ow",
                               {Vertex{1, {0, 0}, Role::kParking, {2}}, Vertex{2, {1, 0}, Role::kNone, {3}},
                                Vertex{3, {2, 0}, Role::kParking, {}}},
                               policy);
  ASSERT_TRUE(lot.ok()) << lot.status().ToString();
  ASSERT_TRUE(PlanPath(*lot, 1, 3).ok());
  Result<std::vector<VertexId>> back = PlanPath(*lot, 3, 1);
  EXPECT_EQ(back.status().code(), Code::kFailedPrecondition);
  EXPECT_THAT(back.status().message(), HasSubstr("in this direction"));
}

TEST(PlanPath, GeneratedLotReachesEveryTargetFromDropoffByShortestPaths) {
  const Lot lot = GenerateLot({1000, 1});
  const VertexId dropoff = lot.WithRole(Role::kDropoff).at(0);
  int checked = 0;
  for (const Vertex& v : lot.vertices()) {
    if (v.role == Role::kNone) continue;
    Result<std::vector<VertexId>> path = PlanPath(lot, dropoff, v.id);
    ASSERT_TRUE(path.ok()) << path.status().ToString();
    EXPECT_EQ(path->front(), dropoff);
    EXPECT_EQ(path->back(), v.id);
    if (++checked % 50 == 0) {
      ExpectWalkable(lot, *path);
      EXPECT_NEAR(PathLength(lot, *path), ReferenceDistance(lot, dropoff, v.id), 1e-9);
    }
  }
  EXPECT_EQ(checked, static_cast<int>(lot.vertices().size() - lot.WithRole(Role::kNone).size()));
}

TEST(PlanPath, GeneratedLotDetoursAroundAnAvoidedLaneVertex) {
  const Lot lot = GenerateLot({1000, 1});
  const VertexId dropoff = lot.WithRole(Role::kDropoff).at(0);
  // A parking spot in the middle of the top aisle, reachable from either spine.
  VertexId target = 0;
  double best = std::numeric_limits<double>::infinity();
  for (VertexId id : lot.WithRole(Role::kParking)) {
    const Point& p = lot.Find(id)->position;
    const double score = std::abs(p.x - 52) - p.y;
    if (score < best) best = score, target = id;
  }
  Result<std::vector<VertexId>> direct = PlanPath(lot, dropoff, target);
  ASSERT_TRUE(direct.ok()) << direct.status().ToString();
  const VertexId blocked = (*direct)[direct->size() - 3];  // the lane vertex before the spot's own
  PlanOptions options;
  options.avoid = {blocked};
  Result<std::vector<VertexId>> detour = PlanPath(lot, dropoff, target, options);
  ASSERT_TRUE(detour.ok()) << detour.status().ToString();
  EXPECT_EQ(std::find(detour->begin(), detour->end(), blocked), detour->end());
  ExpectWalkable(lot, *detour);
  EXPECT_GT(PathLength(lot, *detour), PathLength(lot, *direct));
}

// Planning speed is measured in bench/, not asserted here (timed unit tests
// are flaky on a loaded machine); this checks the large lot is planned right.
TEST(PlanPath, ReachesSpotsAcrossTenThousandVertices) {
  const Lot lot = GenerateLot({10000, 1});
  const VertexId dropoff = lot.WithRole(Role::kDropoff).at(0);
  const std::vector<VertexId> spots = lot.WithRole(Role::kParking);
  for (std::size_t i = 0; i < spots.size(); i += spots.size() / 100) {
    auto path = PlanPath(lot, dropoff, spots[i]);
    ASSERT_TRUE(path.ok()) << path.status().ToString();
    EXPECT_EQ(path->front(), dropoff);
    EXPECT_EQ(path->back(), spots[i]);
    for (std::size_t k = 1; k < path->size(); ++k) {
      ASSERT_TRUE(lot.Adjacent((*path)[k - 1], (*path)[k]));
    }
  }
}

TEST(PathLength, IsZeroForFewerThanTwoVertices) {
  const Lot lot = Seed16();
  EXPECT_EQ(PathLength(lot, {}), 0.0);
  EXPECT_EQ(PathLength(lot, {3}), 0.0);
}

}  // namespace
}  // namespace valet
