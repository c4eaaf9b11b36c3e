// VerticesAt (server/lot/corridor.h): where on seed-16 a reported pose is.
#include "server/lot/corridor.h"

#include <gtest/gtest.h>

#include "server/lot/lot_file.h"
#include "tests/server/lot/seed_lot.h"

namespace valet {
namespace {

Lot Seed16() {
  auto lot = LoadLotFile(lot_testing::LotsDir() / "seed-16.toml");
  EXPECT_TRUE(lot.ok()) << lot.status().ToString();
  return std::move(lot).value();
}

TEST(VerticesAt, WithinAVertexRadiusAndOnALane) {
  const Lot lot = Seed16();
  // On vertex 6 (40, 40): its radius, and the lanes through it.
  EXPECT_EQ(VerticesAt(lot, {40, 40}), (std::vector<VertexId>{1, 2, 5, 6, 7, 10}));
  // Mid-lane 6-10, 3.9 off it: both ends.
  EXPECT_EQ(VerticesAt(lot, {43.9, 50}), (std::vector<VertexId>{6, 10}));
  // 4.1 off it: nowhere.
  EXPECT_TRUE(VerticesAt(lot, {44.1, 50}).empty());
  // The pose (70, 30): on the diagonal lane 4-7.
  EXPECT_EQ(VerticesAt(lot, {70, 30}), (std::vector<VertexId>{4, 7}));
  // Between lanes, on none.
  EXPECT_TRUE(VerticesAt(lot, {70, 50}).empty());
  // Vertex 8 (80, 40) is a leaf off 7: its radius and the lane 7-8.
  EXPECT_EQ(VerticesAt(lot, {79, 41}), (std::vector<VertexId>{7, 8}));
}

}  // namespace
}  // namespace valet
