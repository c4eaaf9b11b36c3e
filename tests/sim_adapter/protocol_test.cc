#include "sim_adapter/protocol.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

namespace valet::dss {
namespace {

constexpr double kTwoPi = 2 * std::numbers::pi;

// The error text of a rejected parse, or a marker that makes the test fail.
template <typename T>
std::string ErrorOf(const Result<T>& r) {
  return r.ok() ? std::string("<parsed OK>") : r.status().message();
}

TEST(ParsePoses, OneLineFormAsTheSimSendsIt) {
  auto p = ParsePoses("poses 2 0 10.5 20 1.5 12 12 3 4 1 30 40 0 0 1 2 12\n");
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  ASSERT_EQ(p->robots.size(), 2u);
  EXPECT_EQ(p->robots[0], (RobotPose{0, 10.5, 20, 1.5, {12, 12, 3, 4}}));
  EXPECT_EQ(p->robots[1], (RobotPose{1, 30, 40, 0, {0, 1, 2, 12}}));
  ASSERT_NE(p->Find(1), nullptr);
  EXPECT_EQ(p->Find(1)->x, 30);
  EXPECT_EQ(p->Find(7), nullptr);
}

TEST(ParsePoses, LinePerRobotFormGivesTheSameResult) {
  auto one = ParsePoses("poses 2 0 10.5 20 1.5 12 12 3 4 1 30 40 0 0 1 2 12");
  auto many = ParsePoses("poses 2\n0 10.5 20 1.5 12 12 3 4\n1 30 40 0 0 1 2 12\n");
  ASSERT_TRUE(one.ok()) << one.status().ToString();
  ASSERT_TRUE(many.ok()) << many.status().ToString();
  EXPECT_EQ(*one, *many);
}

TEST(ParsePoses, ToleratesExtraSpacesTabsAndCrlf) {
  auto p = ParsePoses("  poses\t 1 \r\n   3   4.25 \t 5  0.5 1 2 3 4   \r\n");
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  EXPECT_EQ(p->robots[0], (RobotPose{3, 4.25, 5, 0.5, {1, 2, 3, 4}}));
}

TEST(ParsePoses, ZeroRobotsIsAValidMessage) {
  auto p = ParsePoses("poses 0\n");
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  EXPECT_TRUE(p->robots.empty());
}

TEST(ParsePoses, NormalisesAnglesIntoZeroToTwoPi) {
  auto p = ParsePoses("poses 4 0 1 1 -1.5 12 12 12 12 1 1 1 7 12 12 12 12 "
                      "2 1 1 -6.283185307179586 12 12 12 12 3 1 1 62.8 12 12 12 12");
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  EXPECT_NEAR(p->robots[0].angle_rad, kTwoPi - 1.5, 1e-12);
  EXPECT_NEAR(p->robots[1].angle_rad, 7 - kTwoPi, 1e-12);
  EXPECT_NEAR(p->robots[2].angle_rad, 0, 1e-12);
  EXPECT_NEAR(p->robots[3].angle_rad, std::fmod(62.8, kTwoPi), 1e-12);
  for (const auto& r : p->robots) {
    EXPECT_GE(r.angle_rad, 0);
    EXPECT_LT(r.angle_rad, kTwoPi);
  }
}

TEST(NormaliseAngle, EdgeCasesStayInsideTheHalfOpenRange) {
  EXPECT_EQ(NormaliseAngle(0), 0);
  EXPECT_EQ(NormaliseAngle(kTwoPi), 0);
  EXPECT_FALSE(std::signbit(NormaliseAngle(-0.0)));
  const double tiny = NormaliseAngle(-1e-17);  // would round up to 2π
  EXPECT_GE(tiny, 0);
  EXPECT_LT(tiny, kTwoPi);
  EXPECT_LT(NormaliseAngle(1e300), kTwoPi);
  EXPECT_EQ(NormaliseAngle(1.25), 1.25);
}

TEST(ParsePoses, RejectsAShortRobotLineNamingTheLineAndTheFields) {
  auto p = ParsePoses("poses 2\n0 1 2 3 4 5 6 7\n1 2 3 4 5\n");
  EXPECT_EQ(ErrorOf(p),
            "poses line 3: expected 8 fields \"id x y angle ir_fl ir_ffl ir_ffr ir_fr\", found 5");
  EXPECT_EQ(p.status().code(), Code::kInvalidArgument);
}

TEST(ParsePoses, RejectsTruncatedMessages) {
  EXPECT_EQ(ErrorOf(ParsePoses("poses 3\n0 1 2 3 4 5 6 7\n")),
            "poses 3: truncated, expected 3 robot lines, found 1");
  EXPECT_EQ(ErrorOf(ParsePoses("poses 2 0 1 2 3 4 5 6 7 1 2 3 4 5")),
            "poses 2 on one line: expected 16 fields after the count (8 fields \"id x y angle "
            "ir_fl ir_ffl ir_ffr ir_fr\" per robot), found 13");
  EXPECT_EQ(ErrorOf(ParsePoses("poses")), "poses: missing robot count");
  EXPECT_EQ(ErrorOf(ParsePoses("")), "poses: empty message");
}

TEST(ParsePoses, RejectsExtraRobotLines) {
  EXPECT_EQ(ErrorOf(ParsePoses("poses 1\n0 1 2 3 4 5 6 7\n1 1 2 3 4 5 6 7")),
            "poses 1: expected 1 robot lines, found 2");
  EXPECT_EQ(ErrorOf(ParsePoses("poses 1 0 1 2 3 4 5 6 7\n1 1 2 3 4 5 6 7")),
            "poses 1: unexpected line 2 after a complete one-line message");
}

TEST(ParsePoses, RejectsABadCount) {
  EXPECT_EQ(ErrorOf(ParsePoses("poses two")),
            "poses: robot count \"two\" is not an integer in 0..1024");
  EXPECT_EQ(ErrorOf(ParsePoses("poses -1")),
            "poses: robot count \"-1\" is not an integer in 0..1024");
  EXPECT_EQ(ErrorOf(ParsePoses("poses 99999999999999999999")),
            "poses: robot count \"99999999999999999999\" is not an integer in 0..1024");
  EXPECT_EQ(ErrorOf(ParsePoses("poses 1025")),
            "poses: robot count \"1025\" is not an integer in 0..1024");
}

TEST(ParsePoses, RejectsTheWrongKeyword) {
  EXPECT_EQ(ErrorOf(ParsePoses("pose 1 0 1 2 3 4 5 6 7")), "expected \"poses\", found \"pose\"");
  EXPECT_EQ(ErrorOf(ParsePoses("POSES 0")), "expected \"poses\", found \"POSES\"");
}

TEST(ParsePoses, RejectsBadIds) {
  EXPECT_EQ(ErrorOf(ParsePoses("poses 1 -1 1 2 3 4 5 6 7")),
            "poses robot 1: id \"-1\" is not a non-negative integer");
  EXPECT_EQ(ErrorOf(ParsePoses("poses 1 1.5 1 2 3 4 5 6 7")),
            "poses robot 1: id \"1.5\" is not a non-negative integer");
  EXPECT_EQ(ErrorOf(ParsePoses("poses 1\nx 1 2 3 4 5 6 7")),
            "poses line 2: id \"x\" is not a non-negative integer");
  EXPECT_EQ(ErrorOf(ParsePoses("poses 2\n4 1 2 3 4 5 6 7\n4 1 2 3 4 5 6 7")),
            "poses line 3: duplicate robot id 4");
}

TEST(ParsePoses, RejectsNumbersThatAreNotFinite) {
  EXPECT_EQ(ErrorOf(ParsePoses("poses 1 0 nan 2 3 4 5 6 7")),
            "poses robot 1: x \"nan\" is not a finite number");
  EXPECT_EQ(ErrorOf(ParsePoses("poses 1 0 1 inf 3 4 5 6 7")),
            "poses robot 1: y \"inf\" is not a finite number");
  EXPECT_EQ(ErrorOf(ParsePoses("poses 1 0 1 2 1e999 4 5 6 7")),
            "poses robot 1: angle \"1e999\" is not a finite number");
  EXPECT_EQ(ErrorOf(ParsePoses("poses 1 0 1 2 3 4x 5 6 7")),
            "poses robot 1: ir_fl \"4x\" is not a finite number");
  EXPECT_EQ(ErrorOf(ParsePoses("poses 1 0 1,5 2 3 4 5 6 7")),
            "poses robot 1: x \"1,5\" is not a finite number");
}

TEST(ParsePoses, RejectsIrReadingsOutsideZeroToTwelve) {
  EXPECT_EQ(ErrorOf(ParsePoses("poses 1 0 1 2 3 4 12.5 6 7")),
            "poses robot 1: ir_ffl \"12.5\" is outside 0..12");
  EXPECT_EQ(ErrorOf(ParsePoses("poses 1 0 1 2 3 4 5 -0.1 7")),
            "poses robot 1: ir_ffr \"-0.1\" is outside 0..12");
  EXPECT_EQ(ErrorOf(ParsePoses("poses 1 0 1 2 3 4 5 6 13")),
            "poses robot 1: ir_fr \"13\" is outside 0..12");
}

TEST(ParsePoses, EchoesOnlyABoundedPieceOfAGarbageToken) {
  const std::string junk(1000, 'z');
  auto p = ParsePoses("poses 1 0 " + junk + " 2 3 4 5 6 7");
  ASSERT_FALSE(p.ok());
  EXPECT_LT(p.status().message().size(), 120u);
}

TEST(ParseSet, BothFormsAndLeds) {
  auto one = ParseSet("set 2 0 10 -10.5 1 0 1 3 0 0 0 1 0\n");
  ASSERT_TRUE(one.ok()) << one.status().ToString();
  ASSERT_EQ(one->commands.size(), 2u);
  EXPECT_EQ(one->commands[0], (WheelCommand{0, 10, -10.5, {true, false, true}}));
  EXPECT_EQ(one->commands[1], (WheelCommand{3, 0, 0, {false, true, false}}));
  auto many = ParseSet("set 2\r\n0 10 -10.5 1 0 1\r\n3 0 0 0 1 0\r\n");
  ASSERT_TRUE(many.ok()) << many.status().ToString();
  EXPECT_EQ(*one, *many);
}

TEST(ParseSet, RejectsEachBadField) {
  EXPECT_EQ(ErrorOf(ParseSet("set 1 0 1 2 0 2 0")), "set robot 1: g \"2\" must be 0 or 1");
  EXPECT_EQ(ErrorOf(ParseSet("set 1 0 1 2 0.0 0 0")), "set robot 1: r \"0.0\" must be 0 or 1");
  EXPECT_EQ(ErrorOf(ParseSet("set 1 0 1 2 0 0 yes")), "set robot 1: b \"yes\" must be 0 or 1");
  EXPECT_EQ(ErrorOf(ParseSet("set 1 0 fast 2 0 0 0")),
            "set robot 1: left \"fast\" is not a finite number");
  EXPECT_EQ(ErrorOf(ParseSet("set 1 0 1 nan 0 0 0")),
            "set robot 1: right \"nan\" is not a finite number");
  EXPECT_EQ(ErrorOf(ParseSet("set 1\n0 1 2 0 0")),
            "set line 2: expected 6 fields \"id left right r g b\", found 5");
  EXPECT_EQ(ErrorOf(ParseSet("set 2 0 1 2 0 0 0 0 1 2 0 0 0")),
            "set robot 2: duplicate robot id 0");
}

TEST(ParseSet, AcceptsALeadingPlusSign) {
  auto s = ParseSet("set 1 0 +5 -5 0 0 0");
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  EXPECT_EQ(s->commands[0].left, 5);
}

TEST(ParseClientMessage, Extensions) {
  auto place = ParseClientMessage("place 2 10 20 -1");
  ASSERT_TRUE(place.ok()) << place.status().ToString();
  const auto& p = std::get<PlaceCommand>(*place);
  EXPECT_EQ(p.id, 2);
  EXPECT_EQ(p.x, 10);
  EXPECT_EQ(p.y, 20);
  EXPECT_NEAR(p.angle_rad, kTwoPi - 1, 1e-12);

  auto obstacle = ParseClientMessage("obstacle 50 60\r\n");
  ASSERT_TRUE(obstacle.ok()) << obstacle.status().ToString();
  EXPECT_EQ(std::get<ObstacleCommand>(*obstacle), (ObstacleCommand{true, 50, 60}));
  auto off = ParseClientMessage("obstacle off");
  ASSERT_TRUE(off.ok()) << off.status().ToString();
  EXPECT_FALSE(std::get<ObstacleCommand>(*off).present);

  EXPECT_TRUE(std::holds_alternative<PauseCommand>(*ParseClientMessage("pause")));
  EXPECT_TRUE(std::holds_alternative<ResumeCommand>(*ParseClientMessage(" resume ")));
  EXPECT_TRUE(std::holds_alternative<StatsRequest>(*ParseClientMessage("stats\r")));
  EXPECT_TRUE(std::holds_alternative<SetCommand>(*ParseClientMessage("set 0")));
}

TEST(ParseClientMessage, RejectsMalformedExtensionsAndUnknownCommands) {
  EXPECT_EQ(ErrorOf(ParseClientMessage("place 1 2 3")),
            "place: expected \"place ID X Y ANGLE\" (5 fields), found 4 fields");
  EXPECT_EQ(ErrorOf(ParseClientMessage("place -1 2 3 0")),
            "place: ID \"-1\" is not a non-negative integer");
  EXPECT_EQ(ErrorOf(ParseClientMessage("obstacle on")),
            "obstacle: expected \"obstacle X Y\" or \"obstacle off\" (3 fields), found 2 fields");
  EXPECT_EQ(ErrorOf(ParseClientMessage("obstacle 1 nan")),
            "obstacle: Y \"nan\" is not a finite number");
  EXPECT_EQ(ErrorOf(ParseClientMessage("pause now")),
            "pause: expected \"pause\" (1 fields), found 2 fields");
  EXPECT_EQ(ErrorOf(ParseClientMessage("fly 1")),
            "unknown command \"fly\" (expected set, or one of the extensions place, obstacle, "
            "pause, resume, stats)");
  EXPECT_EQ(ErrorOf(ParseClientMessage("   \r")), "empty message");
  // A client must not be able to send poses to the simulator.
  EXPECT_FALSE(ParseClientMessage("poses 0").ok());
}

TEST(ParseServerMessage, PosesAndStats) {
  auto poses = ParseServerMessage("poses 0");
  ASSERT_TRUE(poses.ok()) << poses.status().ToString();
  EXPECT_TRUE(std::holds_alternative<Poses>(*poses));
  auto stats = ParseServerMessage("stats min_distance 7.5 contacts 3 ticks 120");
  ASSERT_TRUE(stats.ok()) << stats.status().ToString();
  EXPECT_EQ(std::get<StatsReport>(*stats), (StatsReport{7.5, 3, 120}));
  auto none = ParseStats("stats min_distance inf contacts 0 ticks 0");
  ASSERT_TRUE(none.ok()) << none.status().ToString();
  EXPECT_TRUE(std::isinf(none->min_distance));
  EXPECT_EQ(ErrorOf(ParseStats("stats min_distance -1 contacts 0 ticks 0")),
            "stats: min_distance \"-1\" is not a non-negative number");
  EXPECT_EQ(ErrorOf(ParseStats("stats min_distance 1 contacts x ticks 0")),
            "stats: contacts \"x\" is not a non-negative integer");
  EXPECT_EQ(ErrorOf(ParseStats("stats distance 1 contacts 0 ticks 0")),
            "stats: expected \"stats min_distance D contacts C ticks T\"");
  EXPECT_EQ(ErrorOf(ParseServerMessage("set 0")),
            "unknown message \"set\" (expected \"poses\" or \"stats\")");
}

TEST(Format, PosesRoundTripExactly) {
  Poses poses;
  poses.robots.push_back({0, 10.000000000000002, 1.0 / 3, 6.283185307179585, {0, 1e-5, 11.99, 12}});
  poses.robots.push_back({17, 99.5, 0.1, 0, {12, 12, 12, 12}});
  const std::string text = FormatPoses(poses);
  EXPECT_EQ(text.back(), '\n');
  EXPECT_EQ(text.find('\n'), text.size() - 1) << "valet-sim sends poses on one line";
  EXPECT_EQ(text.rfind("poses 2 0 ", 0), 0u);
  auto back = ParsePoses(text);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(*back, poses);
}

TEST(Format, SetAndExtensionsRoundTrip) {
  SetCommand set{{{4, -20, 19.75, {true, true, false}}}};
  EXPECT_EQ(FormatSet(set), "set 1 4 -20 19.75 1 1 0\n");
  for (const ClientMessage& m :
       {ClientMessage{set}, ClientMessage{PlaceCommand{1, 2.5, 3, 1}},
        ClientMessage{ObstacleCommand{true, 40, 41}}, ClientMessage{ObstacleCommand{}},
        ClientMessage{PauseCommand{}}, ClientMessage{ResumeCommand{}},
        ClientMessage{StatsRequest{}}}) {
    const std::string text = FormatClientMessage(m);
    auto back = ParseClientMessage(text);
    ASSERT_TRUE(back.ok()) << text << ": " << back.status().ToString();
    EXPECT_EQ(*back, m) << text;
  }
  EXPECT_EQ(FormatStats({7.25, 2, 30}), "stats min_distance 7.25 contacts 2 ticks 30\n");
}

}  // namespace
}  // namespace valet::dss
