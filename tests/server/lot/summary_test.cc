#include "server/lot/summary.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>

#include "server/lot/generator.h"
#include "server/lot/lot_file.h"
#include "tests/server/lot/seed_lot.h"

namespace valet {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

TEST(SummarizeLot, Seed16ShowsSizeRolesIntersectionsAndPolicy) {
  Result<Lot> lot = LoadLotFile(lot_testing::LotsDir() / "seed-16.toml");
  ASSERT_TRUE(lot.ok()) << lot.status().ToString();
  const std::string summary = SummarizeLot(*lot);
  EXPECT_THAT(summary, HasSubstr("lot seed-16: 16 vertices (ids 1..16), 16 edges (two-way lanes)"));
  EXPECT_THAT(summary, HasSubstr("dropoff:       1: 1\n"));
  EXPECT_THAT(summary, HasSubstr("pickup:        1: 4\n"));
  EXPECT_THAT(summary, HasSubstr("charging:      2: 13 16\n"));
  EXPECT_THAT(summary, HasSubstr("parking:       8: 2 3 5 8 9 12 14 15\n"));
  EXPECT_THAT(summary, HasSubstr("intersections: 4: 6 7 10 11\n"));
  EXPECT_THAT(summary, HasSubstr("connected:     yes"));
  EXPECT_THAT(summary, HasSubstr("battery_low=0.3 battery_charged=0.9"));
  EXPECT_THAT(summary, Not(HasSubstr("warning")));
}

TEST(SummarizeLot, WarnsAboutRoleOnIntersectionAndMissingRoles) {
  Result<Lot> lot = Lot::Build("x",
                               {Vertex{1, {0, 0}, Role::kParking, {2, 3, 4}}, Vertex{2, {1, 0}, Role::kNone, {1}},
                                Vertex{3, {2, 0}, Role::kNone, {1}}, Vertex{4, {3, 0}, Role::kNone, {1}}},
                               Policy{});
  ASSERT_TRUE(lot.ok()) << lot.status().ToString();
  const std::string summary = SummarizeLot(*lot);
  EXPECT_THAT(summary, HasSubstr("warning: vertex 1 is an intersection but has role parking"));
  EXPECT_THAT(summary, HasSubstr("warning: no dropoff vertex"));
}

TEST(SummarizeLot, ListsDisconnectedParts) {
  Result<Lot> lot = Lot::Build("split",
                               {Vertex{1, {0, 0}, Role::kDropoff, {2}}, Vertex{2, {1, 0}, Role::kPickup, {1}},
                                Vertex{3, {5, 5}, Role::kParking, {}}},
                               Policy{});
  ASSERT_TRUE(lot.ok()) << lot.status().ToString();
  const std::string summary = SummarizeLot(*lot);
  EXPECT_THAT(summary, HasSubstr("connected:     no, 2 parts (largest 2)\n    part 2: 3\n"));
  EXPECT_THAT(summary, HasSubstr("warning: the lot is disconnected"));
}

TEST(SummarizeLot, FitsOneScreenForTenThousandVertices) {
  const std::string summary = SummarizeLot(GenerateLot({10000, 1}));
  EXPECT_LE(std::count(summary.begin(), summary.end(), '\n'), 24);
  EXPECT_THAT(summary, HasSubstr("10000 vertices"));
  EXPECT_THAT(summary, HasSubstr("more)"));
}

}  // namespace
}  // namespace valet
