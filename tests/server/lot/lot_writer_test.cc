#include "server/lot/lot_writer.h"

#include <gtest/gtest.h>

#include "server/lot/generator.h"
#include "server/lot/graph_file.h"
#include "server/lot/lot_file.h"
#include "server/lot/policy_rules.h"
#include "tests/server/lot/seed_lot.h"
#include "tests/support/temp_dir.h"

namespace valet {
namespace {

// The seed the committed lots/gen-N files were made with (valet-lotgen --seed 1).
constexpr std::uint32_t kCommittedSeed = 1;

void ExpectSameLot(const Lot& actual, const Lot& expected) {
  EXPECT_EQ(actual.name(), expected.name());
  ASSERT_EQ(actual.vertices().size(), expected.vertices().size());
  for (std::size_t i = 0; i < expected.vertices().size(); ++i) {
    const Vertex& a = actual.vertices()[i];
    const Vertex& e = expected.vertices()[i];
    EXPECT_EQ(a.id, e.id);
    EXPECT_EQ(a.position.x, e.position.x) << "vertex " << e.id;
    EXPECT_EQ(a.position.y, e.position.y) << "vertex " << e.id;
    EXPECT_EQ(a.role, e.role) << "vertex " << e.id;
    EXPECT_EQ(a.neighbours, e.neighbours) << "vertex " << e.id;
  }
  for (const PolicyNumber& rule : PolicyNumbers()) {
    EXPECT_EQ(actual.policy().*rule.field, expected.policy().*rule.field) << rule.key;
  }
  EXPECT_EQ(actual.policy().one_way_lanes, expected.policy().one_way_lanes);
}

TEST(FormatGraph, ReproducesSeed16ModuloTrailingSemicolons) {
  Result<Lot> seed = LoadLotFile(lot_testing::LotsDir() / "seed-16.toml");
  ASSERT_TRUE(seed.ok()) << seed.status().ToString();
  std::string original = lot_testing::Seed16GraphText();
  // The paper's file omits the trailing ';' on one line; the writer never does.
  original.replace(original.find("11;10;15;16;12\n"), 15, "11;10;15;16;12;\n");
  EXPECT_EQ(FormatGraph(*seed), original);
}

TEST(FormatLotToml, GeneratedLotRoundTripsThroughTheLoaders) {
  const Lot lot = GenerateLot({500, 9});
  testing::TempDir dir;
  dir.Write("g.graph", FormatGraph(lot));
  Result<Lot> loaded = LoadLotFile(dir.Write("g.toml", FormatLotToml(lot, "g.graph")));
  ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
  ExpectSameLot(*loaded, lot);
}

TEST(FormatLotToml, KeepsEveryPolicyFieldAndEscapesTheName) {
  Policy policy;
  policy.battery_low = 0.125;
  policy.heartbeat_timeout_s = 1e-3;
  policy.one_way_lanes = true;
  Result<Lot> lot = Lot::Build("a \"quoted\" \\ lot", {Vertex{1, {1, 1}, Role::kParking, {2}}, Vertex{2, {2, 2}, Role::kNone, {}}},
                               policy);
  ASSERT_TRUE(lot.ok()) << lot.status().ToString();
  testing::TempDir dir;
  dir.Write("one.graph", FormatGraph(*lot));
  Result<Lot> loaded = LoadLotFile(dir.Write("one.toml", FormatLotToml(*lot, "one.graph")));
  ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
  ExpectSameLot(*loaded, *lot);
}

class CommittedLot : public ::testing::TestWithParam<int> {};

TEST_P(CommittedLot, EqualsFreshGeneratorOutput) {
  const int n = GetParam();
  const std::string base = "gen-" + std::to_string(n);
  const Lot lot = GenerateLot({n, kCommittedSeed});
  // On failure: valet-lotgen --vertices N --seed 1 --out lots/gen-N
  EXPECT_EQ(lot_testing::ReadFile(lot_testing::LotsDir() / (base + ".graph")), FormatGraph(lot)) << base;
  EXPECT_EQ(lot_testing::ReadFile(lot_testing::LotsDir() / (base + ".toml")), FormatLotToml(lot, base + ".graph")) << base;
}

INSTANTIATE_TEST_SUITE_P(Lots, CommittedLot, ::testing::Values(200, 1000, 10000));

}  // namespace
}  // namespace valet
