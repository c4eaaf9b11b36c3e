#include "server/lot/lot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "server/lot/graph_file.h"
#include "tests/server/lot/seed_lot.h"

namespace valet {
namespace {

Lot Seed16() {
  Result<GraphFile> graph = ParseGraph(lot_testing::Seed16GraphText(), "seed-16.graph", false);
  EXPECT_TRUE(graph.ok()) << graph.status().ToString();
  Result<Lot> lot = Lot::Build("seed-16", std::move(graph->vertices), Policy{});
  EXPECT_TRUE(lot.ok()) << lot.status().ToString();
  return std::move(lot).value();
}

Vertex V(VertexId id, double x, double y, std::vector<VertexId> neighbours, Role role = Role::kNone) {
  return Vertex{id, {x, y}, role, std::move(neighbours)};
}

std::string BuildError(std::vector<Vertex> vertices, Policy policy = {}) {
  Result<Lot> lot = Lot::Build("t", std::move(vertices), policy);
  EXPECT_FALSE(lot.ok());
  EXPECT_EQ(lot.status().code(), Code::kInvalidArgument);
  return lot.status().message();
}

TEST(RoleName, RoundTripsThroughParseRole) {
  for (Role role : {Role::kNone, Role::kDropoff, Role::kPickup, Role::kCharging, Role::kParking}) {
    EXPECT_EQ(ParseRole(RoleName(role)), role);
  }
  EXPECT_EQ(RoleName(Role::kCharging), "charging");
  EXPECT_FALSE(ParseRole("Parking").has_value());
  EXPECT_FALSE(ParseRole("").has_value());
}

TEST(Lot, Seed16HasSixteenEdgesAndItsFourIntersections) {
  const Lot lot = Seed16();
  EXPECT_EQ(lot.vertices().size(), 16u);
  EXPECT_EQ(lot.edge_count(), 16u);
  std::vector<VertexId> intersections;
  for (const Vertex& v : lot.vertices()) {
    if (lot.IsIntersection(v.id)) intersections.push_back(v.id);
  }
  EXPECT_EQ(intersections, (std::vector<VertexId>{6, 7, 10, 11}));
  EXPECT_EQ(lot.UndirectedDegree(10), 6u);
  EXPECT_EQ(lot.UndirectedDegree(1), 1u);
  EXPECT_EQ(lot.Components().size(), 1u);
}

TEST(Lot, FindAndAdjacentFollowTheFile) {
  const Lot lot = Seed16();
  ASSERT_NE(lot.Find(6), nullptr);
  EXPECT_EQ(lot.Find(6)->neighbours, (std::vector<VertexId>{7, 5, 10, 2, 1}));
  EXPECT_EQ(lot.Find(0), nullptr);
  EXPECT_EQ(lot.Find(17), nullptr);
  EXPECT_TRUE(lot.Contains(16));
  EXPECT_TRUE(lot.Adjacent(6, 10));
  EXPECT_TRUE(lot.Adjacent(10, 6));
  EXPECT_FALSE(lot.Adjacent(7, 11));
  EXPECT_FALSE(lot.Adjacent(99, 1));
}

TEST(Lot, DistanceIsEuclideanAndNanForUnknownIds) {
  const Lot lot = Seed16();
  EXPECT_DOUBLE_EQ(lot.Distance(1, 6), std::sqrt(800.0));
  EXPECT_DOUBLE_EQ(lot.Distance(6, 7), 20.0);
  EXPECT_TRUE(std::isnan(lot.Distance(1, 99)));
}

TEST(Lot, BuildSortsVerticesByIdAndIndexesSparseIds) {
  Result<Lot> lot = Lot::Build("sparse", {V(1000000, 5, 5, {-7}), V(-7, 1, 1, {1000000})}, Policy{});
  ASSERT_TRUE(lot.ok()) << lot.status().ToString();
  EXPECT_EQ(lot->vertices().front().id, -7);
  EXPECT_EQ(lot->IndexOf(1000000), 1u);
  EXPECT_EQ(lot->IndexOf(5), Lot::kNoIndex);
  EXPECT_TRUE(lot->Adjacent(-7, 1000000));
}

TEST(Lot, WithRoleListsIdsInOrder) {
  Result<Lot> lot = Lot::Build("r", {V(3, 0, 0, {1}, Role::kParking), V(1, 1, 0, {3, 2}), V(2, 2, 0, {1}, Role::kParking)},
                               Policy{});
  ASSERT_TRUE(lot.ok()) << lot.status().ToString();
  EXPECT_EQ(lot->WithRole(Role::kParking), (std::vector<VertexId>{2, 3}));
  EXPECT_EQ(lot->WithRole(Role::kNone), std::vector<VertexId>{1});
  EXPECT_TRUE(lot->WithRole(Role::kCharging).empty());
}

TEST(Lot, OneWayLaneCountsOnceAndIsDirected) {
  Policy one_way;
  one_way.one_way_lanes = true;
  Result<Lot> lot = Lot::Build("ow", {V(1, 0, 0, {2}), V(2, 1, 0, {3}), V(3, 2, 0, {2})}, one_way);
  ASSERT_TRUE(lot.ok()) << lot.status().ToString();
  EXPECT_EQ(lot->edge_count(), 2u);
  EXPECT_TRUE(lot->Adjacent(1, 2));
  EXPECT_FALSE(lot->Adjacent(2, 1));
  EXPECT_EQ(lot->UndirectedDegree(2), 2u);
  EXPECT_EQ(lot->Components().size(), 1u);  // weakly connected
}

TEST(Lot, ComponentsComeLargestFirstThenBySmallestId) {
  Result<Lot> lot = Lot::Build("parts",
                               {V(1, 0, 0, {}), V(2, 1, 0, {3}), V(3, 2, 0, {2}), V(4, 3, 0, {5}),
                                V(5, 4, 0, {4, 6}), V(6, 5, 0, {5})},
                               Policy{});
  ASSERT_TRUE(lot.ok()) << lot.status().ToString();
  EXPECT_EQ(lot->Components(), (std::vector<std::vector<VertexId>>{{4, 5, 6}, {2, 3}, {1}}));
}

TEST(LotBuild, RejectsEmptyLot) { EXPECT_EQ(BuildError({}), "lot 't': a lot needs at least one vertex"); }

TEST(LotBuild, RejectsDuplicateId) {
  EXPECT_EQ(BuildError({V(1, 0, 0, {}), V(1, 1, 1, {})}), "lot 't': vertex id 1 appears twice");
}

TEST(LotBuild, RejectsUnknownNeighbour) {
  EXPECT_EQ(BuildError({V(1, 0, 0, {2})}), "lot 't': vertex 1 lists unknown neighbour 2");
}

TEST(LotBuild, RejectsSelfLoop) {
  EXPECT_EQ(BuildError({V(1, 0, 0, {1})}), "lot 't': vertex 1 lists itself as a neighbour");
}

TEST(LotBuild, RejectsDuplicateNeighbour) {
  EXPECT_EQ(BuildError({V(1, 0, 0, {2, 2}), V(2, 1, 0, {1})}), "lot 't': vertex 1 lists neighbour 2 twice");
}

TEST(LotBuild, RejectsOneSidedEdgeWithoutOneWayLanes) {
  EXPECT_EQ(BuildError({V(1, 0, 0, {2}), V(2, 1, 0, {})}),
            "lot 't': vertex 1 lists 2 but 2 does not list 1 (one_way_lanes is off)");
}

TEST(LotBuild, RejectsInvalidPolicy) {
  Policy policy;
  policy.vertex_radius = 0;
  EXPECT_EQ(BuildError({V(1, 0, 0, {})}, policy), "lot 't': policy: vertex_radius must be greater than 0, found 0");
}

}  // namespace
}  // namespace valet
