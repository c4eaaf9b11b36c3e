#include "sim_adapter/sim/spawn.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "server/lot/lot_file.h"

namespace valet::sim {
namespace {

TEST(SpawnFile, ParsesLinesCommentsAndCrlf) {
  auto poses = ParseSpawnText("# x y angle\r\n10 20 0\r\n\r\n  30.5\t40 -1.5 # trailing\n",
                              "spawn.txt");
  ASSERT_TRUE(poses.ok()) << poses.status().ToString();
  ASSERT_EQ(poses->size(), 2u);
  EXPECT_EQ((*poses)[1], (Pose2{{30.5, 40}, -1.5}));
}

TEST(SpawnFile, ErrorsNameTheFileAndLine) {
  EXPECT_EQ(ParseSpawnText("10 20 0\n1 2\n", "s.txt").status().message(),
            "s.txt:2: expected 3 fields \"x y angle\", found 2");
  EXPECT_EQ(ParseSpawnText("10 twenty 0\n", "s.txt").status().message(),
            "s.txt:1: \"x y angle\" must be finite numbers");
  EXPECT_EQ(LoadSpawnFile("/nonexistent/spawn.txt").status().code(), Code::kNotFound);
}

TEST(SpawnVertices, ParsesACommaList) {
  auto ids = ParseVertexList("1, 4,13");
  ASSERT_TRUE(ids.ok()) << ids.status().ToString();
  EXPECT_EQ(*ids, (std::vector<VertexId>{1, 4, 13}));
  EXPECT_FALSE(ParseVertexList("1,,2").ok());
  EXPECT_FALSE(ParseVertexList("a").ok());
}

TEST(SpawnOnLot, PlacesOnTheVertexFacingItsFirstEdge) {
  std::vector<Vertex> vertices = {{1, {10, 10}, Role::kNone, {2}},
                                  {2, {10, 30}, Role::kNone, {1, 3}},
                                  {3, {30, 30}, Role::kNone, {2}}};
  auto lot = Lot::Build("test", vertices, Policy{});
  ASSERT_TRUE(lot.ok()) << lot.status().ToString();
  auto poses = SpawnOnLot(*lot, {1, 3});
  ASSERT_TRUE(poses.ok()) << poses.status().ToString();
  EXPECT_EQ((*poses)[0].position, (Vec2{10, 10}));
  EXPECT_NEAR((*poses)[0].angle_rad, std::numbers::pi / 2, 1e-12);  // towards vertex 2, +y
  EXPECT_NEAR((*poses)[1].angle_rad, std::numbers::pi, 1e-12);      // towards vertex 2, -x
  EXPECT_EQ(SpawnOnLot(*lot, {9}).status().code(), Code::kNotFound);
}

TEST(DefaultSpawn, RowsThatDoNotTouch) {
  auto poses = DefaultSpawn(12, 100, 10);
  ASSERT_EQ(poses.size(), 12u);
  EXPECT_EQ(poses[0].position, (Vec2{10, 10}));
  EXPECT_EQ(poses[9].position, (Vec2{10, 20}));
  EXPECT_TRUE(DefaultSpawn(82, 100, 10).empty());
}

}  // namespace
}  // namespace valet::sim
