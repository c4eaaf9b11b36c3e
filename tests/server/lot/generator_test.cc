#include "server/lot/generator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "server/lot/lot_writer.h"

namespace valet {
namespace {

TEST(GenerateLot, SameSeedGivesIdenticalFiles) {
  const Lot a = GenerateLot({1000, 7});
  const Lot b = GenerateLot({1000, 7});
  EXPECT_EQ(FormatGraph(a), FormatGraph(b));
  EXPECT_EQ(FormatLotToml(a, "g.graph"), FormatLotToml(b, "g.graph"));
}

TEST(GenerateLot, DifferentSeedsPlaceChargersDifferently) {
  EXPECT_NE(GenerateLot({1000, 1}).WithRole(Role::kCharging), GenerateLot({1000, 2}).WithRole(Role::kCharging));
}

class GeneratedSize : public ::testing::TestWithParam<int> {};

TEST_P(GeneratedSize, IsWithinTwoPercentOfTarget) {
  const int target = GetParam();
  const Lot lot = GenerateLot({target, 1});
  EXPECT_LE(std::abs(static_cast<int>(lot.vertices().size()) - target), target / 50);
  EXPECT_EQ(lot.vertices().front().id, 1);
  EXPECT_EQ(lot.vertices().back().id, static_cast<VertexId>(lot.vertices().size()));
}

TEST_P(GeneratedSize, IsConnectedAndEveryLeafIsATarget) {
  const Lot lot = GenerateLot({GetParam(), 3});
  EXPECT_EQ(lot.Components().size(), 1u);
  for (const Vertex& v : lot.vertices()) {
    if (lot.UndirectedDegree(v.id) == 1) {
      // Spine ends are dead ends without a role; every other leaf is a spot.
      const bool spine_end = v.position.x == 96.0;
      EXPECT_TRUE(spine_end || v.role != Role::kNone) << "leaf " << v.id << " has no role";
    }
    if (v.role != Role::kNone) {
      EXPECT_EQ(lot.UndirectedDegree(v.id), 1u) << "target " << v.id << " is not a leaf";
    }
  }
}

TEST_P(GeneratedSize, FitsTheArenaWithoutOverlappingVertices) {
  const Lot lot = GenerateLot({GetParam(), 1});
  const double radius = lot.policy().vertex_radius;
  for (const Vertex& v : lot.vertices()) {
    EXPECT_GE(v.position.x, 0.0);
    EXPECT_LE(v.position.x, 100.0);
    EXPECT_GE(v.position.y, 0.0);
    EXPECT_LE(v.position.y, 100.0);
    for (VertexId n : v.neighbours) EXPECT_GT(lot.Distance(v.id, n), 2 * radius) << v.id << "–" << n;
  }
}

TEST_P(GeneratedSize, HasOneDropoffOnePickupNearEachOtherAndAFewChargers) {
  const Lot lot = GenerateLot({GetParam(), 1});
  ASSERT_EQ(lot.WithRole(Role::kDropoff).size(), 1u);
  ASSERT_EQ(lot.WithRole(Role::kPickup).size(), 1u);
  EXPECT_LT(lot.Distance(lot.WithRole(Role::kDropoff)[0], lot.WithRole(Role::kPickup)[0]), 15.0);
  const std::size_t chargers = lot.WithRole(Role::kCharging).size();
  EXPECT_GE(chargers, 2u);
  EXPECT_LE(chargers, 32u);
  // Tiny lots are mostly spine and entrance; real-sized ones mostly spots.
  EXPECT_GE(lot.WithRole(Role::kParking).size(), 1u);
  if (GetParam() >= 200) {
    EXPECT_GT(lot.WithRole(Role::kParking).size(), lot.vertices().size() / 2);
  }
}

INSTANTIATE_TEST_SUITE_P(Sizes, GeneratedSize, ::testing::Values(16, 17, 18, 50, 200, 1000, 3001, 10000));

TEST(GenerateLot, ClampsTargetsBelowTheMinimum) {
  EXPECT_EQ(GenerateLot({3, 1}).vertices().size(), static_cast<std::size_t>(kMinGeneratedVertices));
}

}  // namespace
}  // namespace valet
