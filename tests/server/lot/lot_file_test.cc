#include "server/lot/lot_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "tests/server/lot/seed_lot.h"
#include "tests/support/temp_dir.h"

namespace valet {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

// The TOML header every error test starts from: lines 1-2; [roles] on 4.
constexpr std::string_view kHeader =
    "name = \"t\"\n"
    "graph = \"seed.graph\"\n"
    "\n";

class LotFileTest : public ::testing::Test {
 protected:
  LotFileTest() { dir_.Write("seed.graph", lot_testing::Seed16GraphText()); }

  Result<Lot> Load(std::string_view toml) { return LoadLotFile(dir_.Write("t.toml", toml)); }

  std::string ErrorOf(std::string_view toml) {
    Result<Lot> lot = Load(toml);
    EXPECT_FALSE(lot.ok()) << "loaded although it should not";
    EXPECT_EQ(lot.status().code(), Code::kInvalidArgument);
    return lot.status().message();
  }

  std::string File() const { return (dir_.path() / "t.toml").string(); }

  testing::TempDir dir_;
};

TEST(LoadLotFile, BundledSeed16HasTheChosenRoles) {
  Result<Lot> lot = LoadLotFile(lot_testing::LotsDir() / "seed-16.toml");
  ASSERT_TRUE(lot.ok()) << lot.status().ToString();
  EXPECT_EQ(lot->name(), "seed-16");
  EXPECT_EQ(lot->vertices().size(), 16u);
  EXPECT_EQ(lot->WithRole(Role::kDropoff), std::vector<VertexId>{1});
  EXPECT_EQ(lot->WithRole(Role::kPickup), std::vector<VertexId>{4});
  EXPECT_EQ(lot->WithRole(Role::kCharging), (std::vector<VertexId>{13, 16}));
  EXPECT_EQ(lot->WithRole(Role::kParking), (std::vector<VertexId>{2, 3, 5, 8, 9, 12, 14, 15}));
  EXPECT_EQ(lot->WithRole(Role::kNone), (std::vector<VertexId>{6, 7, 10, 11}));
  EXPECT_EQ(lot->policy().battery_low, 0.3);
  EXPECT_EQ(lot->policy().max_wheel_speed, 20.0);
  EXPECT_EQ(lot->policy().max_deviation, 4.0);  // not in the file: the vertex radius
  EXPECT_FALSE(lot->policy().one_way_lanes);
}

TEST_F(LotFileTest, NameDefaultsToStemAndPolicyToDefaults) {
  Result<Lot> lot = Load("graph = \"seed.graph\"\n[policy]\nvertex_radius = 2\n");
  ASSERT_TRUE(lot.ok()) << lot.status().ToString();
  EXPECT_EQ(lot->name(), "t");
  EXPECT_EQ(lot->policy().vertex_radius, 2.0);
  EXPECT_EQ(lot->policy().max_deviation, 2.0);  // follows the radius
  EXPECT_EQ(lot->policy().obstruction_timeout_s, Policy{}.obstruction_timeout_s);
  EXPECT_TRUE(lot->WithRole(Role::kParking).empty());
}

TEST_F(LotFileTest, AllowsRoleOnIntersection) {
  Result<Lot> lot = Load(std::string(kHeader) + "[roles]\nparking = [6]\n");
  ASSERT_TRUE(lot.ok()) << lot.status().ToString();
  EXPECT_EQ(lot->Find(6)->role, Role::kParking);
}

TEST_F(LotFileTest, OneWayLanesPolicyAdmitsOneSidedGraph) {
  dir_.Write("oneway.graph", "2\n1;1\n2;2\n1;2\n2\n");
  EXPECT_THAT(ErrorOf("graph = \"oneway.graph\"\n"), HasSubstr("oneway.graph:4: expected vertex 2 to list 1 back"));
  Result<Lot> lot = Load("graph = \"oneway.graph\"\n[policy]\none_way_lanes = true\n");
  ASSERT_TRUE(lot.ok()) << lot.status().ToString();
  EXPECT_TRUE(lot->Adjacent(1, 2));
  EXPECT_FALSE(lot->Adjacent(2, 1));
}

TEST_F(LotFileTest, RejectsUnknownRoleName) {
  EXPECT_EQ(ErrorOf(std::string(kHeader) + "[roles]\ngarage = [2]\n"),
            File() + ":5: [roles] unknown role 'garage' (expected dropoff, pickup, charging or parking)");
  EXPECT_EQ(ErrorOf(std::string(kHeader) + "[roles]\nnone = [2]\n"),
            File() + ":5: [roles] unknown role 'none' (expected dropoff, pickup, charging or parking)");
}

TEST_F(LotFileTest, RejectsUnknownVertexId) {
  EXPECT_EQ(ErrorOf(std::string(kHeader) + "[roles]\nparking = [2, 17]\n"),
            File() + ":5: [roles] parking: unknown vertex 17 (not in the graph)");
}

TEST_F(LotFileTest, RejectsRoleListThatIsNotIds) {
  EXPECT_EQ(ErrorOf(std::string(kHeader) + "[roles]\nparking = 2\n"),
            File() + ":5: [roles] parking: expected an array of vertex ids, found an integer");
  EXPECT_EQ(ErrorOf(std::string(kHeader) + "[roles]\nparking = [\"2\"]\n"),
            File() + ":5: [roles] parking: expected a vertex id, found a string");
}

TEST_F(LotFileTest, RejectsVertexGivenTwoRoles) {
  EXPECT_EQ(ErrorOf(std::string(kHeader) + "[roles]\nparking = [2]\ncharging = [13, 2]\n"),
            File() + ":6: [roles] vertex 2 is given two roles, parking and charging");
}

TEST_F(LotFileTest, RejectsVertexListedTwiceForOneRole) {
  EXPECT_EQ(ErrorOf(std::string(kHeader) + "[roles]\nparking = [2, 3, 2]\n"),
            File() + ":5: [roles] parking: vertex 2 is listed twice");
}

TEST_F(LotFileTest, RejectsUnknownPolicyKey) {
  EXPECT_EQ(ErrorOf(std::string(kHeader) + "[policy]\nbattery_lo = 0.2\n"),
            File() + ":5: [policy] unknown key 'battery_lo'");
}

TEST_F(LotFileTest, RejectsPolicyNumberOutOfRange) {
  EXPECT_EQ(ErrorOf(std::string(kHeader) + "[policy]\nbattery_low = 1.5\n"),
            File() + ":5: [policy] battery_low must be in 0..1, found 1.5");
  EXPECT_EQ(ErrorOf(std::string(kHeader) + "[policy]\n\nobstruction_timeout_s = -10\n"),
            File() + ":6: [policy] obstruction_timeout_s must be greater than 0, found -10");
  EXPECT_EQ(ErrorOf(std::string(kHeader) + "[policy]\nvertex_radius = inf\n"),
            File() + ":5: [policy] vertex_radius must be greater than 0, found inf");
  // Written down, a deviation must be a real width: 0 is not "the default".
  EXPECT_EQ(ErrorOf(std::string(kHeader) + "[policy]\nmax_deviation = 0\n"),
            File() + ":5: [policy] max_deviation must be greater than 0, found 0");
}

TEST_F(LotFileTest, ReadsMaxDeviation) {
  Result<Lot> lot = Load(std::string(kHeader) + "[policy]\nvertex_radius = 5\nmax_deviation = 2.5\n");
  ASSERT_TRUE(lot.ok()) << lot.status().ToString();
  EXPECT_EQ(lot->policy().vertex_radius, 5.0);
  EXPECT_EQ(lot->policy().max_deviation, 2.5);
}

TEST_F(LotFileTest, RejectsBatteryLowNotBelowCharged) {
  EXPECT_EQ(ErrorOf(std::string(kHeader) + "[policy]\nbattery_charged = 0.5\nbattery_low = 0.6\n"),
            File() + ":6: [policy] battery_low must be below battery_charged, found battery_low 0.6 and "
                     "battery_charged 0.5");
}

TEST_F(LotFileTest, RejectsPolicyValueOfWrongType) {
  EXPECT_EQ(ErrorOf(std::string(kHeader) + "[policy]\nvertex_radius = \"4\"\n"),
            File() + ":5: [policy] vertex_radius: expected a number, found a string");
  EXPECT_EQ(ErrorOf(std::string(kHeader) + "[policy]\none_way_lanes = 1\n"),
            File() + ":5: [policy] one_way_lanes: expected a boolean, found an integer");
}

TEST_F(LotFileTest, RejectsUnknownTopLevelKey) {
  EXPECT_EQ(ErrorOf(std::string(kHeader) + "graf = \"x\"\n"),
            File() + ":4: unknown key 'graf' (expected name, graph, roles or policy)");
}

TEST_F(LotFileTest, RejectsMissingOrMistypedGraphKey) {
  EXPECT_THAT(ErrorOf("name = \"t\"\n"), StartsWith(File() + ": missing key 'graph'"));
  EXPECT_EQ(ErrorOf("graph = 16\n"), File() + ":1: key 'graph': expected a string, found an integer");
}

TEST_F(LotFileTest, UnreadableGraphIsNotFoundAndNamesBothFiles) {
  Result<Lot> lot = Load("\ngraph = \"absent.graph\"\n");
  ASSERT_FALSE(lot.ok());
  EXPECT_EQ(lot.status().code(), Code::kNotFound);
  EXPECT_THAT(lot.status().message(), StartsWith(File() + ":2: key 'graph': cannot read "));
  EXPECT_THAT(lot.status().message(), HasSubstr("absent.graph"));
}

TEST_F(LotFileTest, GraphErrorNamesGraphFileAndLine) {
  dir_.Write("bad.graph", "2\n1;1\n2;2\n1;2\n2;2\n");
  EXPECT_EQ(ErrorOf("graph = \"bad.graph\"\n"),
            (dir_.path() / "bad.graph").string() +
                ":5: expected neighbours of vertex 2 other than itself, found 2 (a self-loop)");
}

TEST_F(LotFileTest, TomlSyntaxErrorKeepsLineAndColumn) {
  EXPECT_THAT(ErrorOf(std::string(kHeader) + "[roles\n"), StartsWith(File() + ":4:7: "));
}

TEST(LoadLotFile, MissingLotFileIsNotFound) {
  testing::TempDir dir;
  Result<Lot> lot = LoadLotFile(dir.path() / "absent.toml");
  ASSERT_FALSE(lot.ok());
  EXPECT_EQ(lot.status().code(), Code::kNotFound);
  EXPECT_THAT(lot.status().message(), HasSubstr("absent.toml"));
}

}  // namespace
}  // namespace valet
