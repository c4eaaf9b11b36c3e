#include "server/lot/generator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>

#include "server/lot/lot_file.h"
#include "server/lot/lot_writer.h"
#include "tests/server/lot/seed_lot.h"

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

// Bays: N entrance lanes, each an entrance vertex with its own drop-off and
// pick-up leaf, on a frontage road from spine to spine.
struct BaysCase {
  int vertices;
  int bays;
};

class GeneratedBays : public ::testing::TestWithParam<BaysCase> {};

TEST_P(GeneratedBays, HasOneDropoffAndOnePickupPerBay) {
  const auto [vertices, bays] = GetParam();
  const Lot lot = GenerateLot({.target_vertices = vertices, .seed = 1, .bays = bays});
  EXPECT_EQ(lot.WithRole(Role::kDropoff).size(), static_cast<std::size_t>(bays));
  EXPECT_EQ(lot.WithRole(Role::kPickup).size(), static_cast<std::size_t>(bays));
  // Each drop-off shares its entrance vertex with exactly one pick-up.
  for (VertexId d : lot.WithRole(Role::kDropoff)) {
    ASSERT_EQ(lot.UndirectedDegree(d), 1u);
    const VertexId entrance = lot.Find(d)->neighbours.front();
    int pickups = 0;
    for (VertexId n : lot.Find(entrance)->neighbours) pickups += lot.Find(n)->role == Role::kPickup ? 1 : 0;
    EXPECT_EQ(pickups, 1) << "entrance " << entrance;
  }
}

TEST_P(GeneratedBays, HasExactlyTheTargetVertexCount) {
  const auto [vertices, bays] = GetParam();
  const Lot lot = GenerateLot({.target_vertices = vertices, .seed = 2, .bays = bays});
  EXPECT_EQ(lot.vertices().size(), static_cast<std::size_t>(vertices));
  EXPECT_EQ(lot.vertices().back().id, static_cast<VertexId>(vertices));
}

TEST_P(GeneratedBays, IsConnectedTwoWayAndFitsTheArena) {
  const auto [vertices, bays] = GetParam();
  const Lot lot = GenerateLot({.target_vertices = vertices, .seed = 3, .bays = bays});
  EXPECT_EQ(lot.Components().size(), 1u);
  const double radius = lot.policy().vertex_radius;
  for (const Vertex& v : lot.vertices()) {
    EXPECT_GE(v.position.x, 0.0);
    EXPECT_LE(v.position.x, 100.0);
    EXPECT_GE(v.position.y, 0.0);
    EXPECT_LE(v.position.y, 100.0);
    for (VertexId n : v.neighbours) {
      EXPECT_GT(lot.Distance(v.id, n), 2 * radius) << v.id << "–" << n;
      const auto& back = lot.Find(n)->neighbours;
      EXPECT_NE(std::find(back.begin(), back.end(), v.id), back.end()) << v.id << "–" << n << " is one-way";
    }
    if (v.role != Role::kNone) {
      EXPECT_EQ(lot.UndirectedDegree(v.id), 1u) << "target " << v.id << " is not a leaf";
    }
  }
}

TEST_P(GeneratedBays, IsDeterministic) {
  const auto [vertices, bays] = GetParam();
  const GeneratorOptions options{.target_vertices = vertices, .seed = 5, .bays = bays};
  EXPECT_EQ(FormatGraph(GenerateLot(options)), FormatGraph(GenerateLot(options)));
  EXPECT_EQ(FormatLotToml(GenerateLot(options), "g.graph"), FormatLotToml(GenerateLot(options), "g.graph"));
}

INSTANTIATE_TEST_SUITE_P(Sizes, GeneratedBays,
                         ::testing::Values(BaysCase{19, 2}, BaysCase{50, 3}, BaysCase{200, 3}, BaysCase{201, 4},
                                           BaysCase{1000, 6}, BaysCase{1000, kMaxBays}, BaysCase{10000, 5}));

TEST(GenerateLot, OneBayIsTheLotAsItAlwaysWas) {
  for (int n : {16, 200, 1000}) {
    const Lot implicit = GenerateLot({n, 1});
    const Lot explicit_one = GenerateLot({.target_vertices = n, .seed = 1, .bays = 1});
    EXPECT_EQ(FormatGraph(implicit), FormatGraph(explicit_one));
    EXPECT_EQ(FormatLotToml(implicit, "g.graph"), FormatLotToml(explicit_one, "g.graph"));
    EXPECT_EQ(explicit_one.name(), "gen-" + std::to_string(n) + "-seed-1");
  }
}

TEST(GenerateLot, RefusesBadBays) {
  for (int bays : {0, -1, kMaxBays + 1}) {
    const Result<Lot> lot = TryGenerateLot({.target_vertices = 200, .seed = 1, .bays = bays});
    ASSERT_FALSE(lot.ok()) << bays;
    EXPECT_EQ(lot.status().code(), Code::kInvalidArgument);
    EXPECT_NE(lot.status().message().find("bays must be 1..8"), std::string::npos) << lot.status().message();
  }
  // Three more vertices per extra bay than the smallest lot.
  EXPECT_TRUE(TryGenerateLot({.target_vertices = 19, .seed = 1, .bays = 2}).ok());
  const Result<Lot> small = TryGenerateLot({.target_vertices = 18, .seed = 1, .bays = 2});
  ASSERT_FALSE(small.ok());
  EXPECT_NE(small.status().message().find("2 bays need at least 19 vertices"), std::string::npos)
      << small.status().message();
}

// On failure: valet-lotgen --vertices N --bays B --out lots/gen-N-Bbays
TEST(GenerateLot, CommittedBaysLotsEqualFreshGeneratorOutput) {
  for (const auto [n, bays] : {BaysCase{200, 3}, BaysCase{1000, 6}}) {
    const std::string base = "gen-" + std::to_string(n) + "-" + std::to_string(bays) + "bays";
    const Lot lot = GenerateLot({.target_vertices = n, .seed = 1, .bays = bays});
    EXPECT_EQ(lot_testing::ReadFile(lot_testing::LotsDir() / (base + ".graph")), FormatGraph(lot)) << base;
    EXPECT_EQ(lot_testing::ReadFile(lot_testing::LotsDir() / (base + ".toml")), FormatLotToml(lot, base + ".graph"))
        << base;
    Result<Lot> loaded = LoadLotFile(lot_testing::LotsDir() / (base + ".toml"));
    EXPECT_TRUE(loaded.ok()) << loaded.status().ToString();
  }
}

TEST(GenerateLot, ClampsTargetsBelowTheMinimum) {
  EXPECT_EQ(GenerateLot({3, 1}).vertices().size(), static_cast<std::size_t>(kMinGeneratedVertices));
}

}  // namespace
}  // namespace valet
