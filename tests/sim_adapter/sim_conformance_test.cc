// valet-sim as a black box: a real process on an ephemeral port, spoken to
// over TCP exactly as a dss client would.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include "sim_adapter/protocol.h"
#include "tests/sim_adapter/sim_process.h"

namespace valet::testing {
namespace {

using dss::Poses;

// A spawn file in the test's temporary directory.
std::string WriteSpawnFile(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}

TEST(SimConformance, ListensOnAnEphemeralPortAndSendsPosesEveryTick) {
  auto sim = SimProcess::Start({"--robots", "3", "--tick-ms", "5"});
  ASSERT_TRUE(sim);
  EXPECT_NE(sim->port(), 0);
  auto client = SimClient::Connect(sim->port());
  ASSERT_TRUE(client);
  for (int i = 0; i < 5; ++i) {
    auto poses = client->NextPoses();
    ASSERT_TRUE(poses);
    ASSERT_EQ(poses->robots.size(), 3u);
    for (int id = 0; id < 3; ++id) {
      const dss::RobotPose* r = poses->Find(id);
      ASSERT_NE(r, nullptr) << "ids start at 0";
      EXPECT_GE(r->angle_rad, 0);
      EXPECT_LT(r->angle_rad, 2 * std::numbers::pi);
    }
  }
}

TEST(SimConformance, TwoClientsEachDriveTheirOwnRobot) {
  const std::string spawn = WriteSpawnFile("two.spawn", "30 30 0\n70 70 0\n");
  auto sim = SimProcess::Start({"--spawn-file", spawn, "--tick-ms", "5"});
  ASSERT_TRUE(sim);
  auto car0 = SimClient::Connect(sim->port());
  auto car1 = SimClient::Connect(sim->port());
  ASSERT_TRUE(car0 && car1);
  ASSERT_TRUE(car0->Send("set 1 0 10 10 1 0 0\n"));       // forward, +x
  ASSERT_TRUE(car1->Send("set 1\r\n1 -10 -10 0 1 0\r\n"));  // backward, the multi-line form
  auto moved = [](const Poses& p) {
    return p.Find(0)->x > 35 && p.Find(1)->x < 65;
  };
  auto seen0 = car0->PosesUntil(moved);
  ASSERT_TRUE(seen0) << "car 0 never saw both robots move";
  EXPECT_NEAR(seen0->Find(0)->y, 30, 1e-9);
  EXPECT_NEAR(seen0->Find(1)->y, 70, 1e-9);
  EXPECT_TRUE(car1->PosesUntil(moved)) << "both clients receive every robot's poses";
}

TEST(SimConformance, MalformedCommandsAreReportedAndIgnored) {
  auto sim = SimProcess::Start({"--robots", "2", "--tick-ms", "5"});
  ASSERT_TRUE(sim);
  auto client = SimClient::Connect(sim->port());
  ASSERT_TRUE(client);
  auto start = client->NextPoses();
  ASSERT_TRUE(start);
  ASSERT_TRUE(client->Send(
      "hello\n"
      "set 1 0 10 10 1 0\n"          // a field short
      "set 1 0 nan 10 0 0 0\n"
      "set 2 0 10 10 0 0 0 7 1 1 0 0 0\n"  // robot 7 does not exist: nothing moves
      "place 0 -50 10 0\n"
      "obstacle over_there\n"
      "\x01\x02\xff garbage\n"
      "stats\n"));
  auto stats = client->NextStats();
  ASSERT_TRUE(stats) << "the sim still answers after the garbage";
  auto later = client->NextPoses();
  ASSERT_TRUE(later);
  EXPECT_EQ(later->Find(0)->x, start->Find(0)->x) << "no malformed command moved robot 0";
  EXPECT_EQ(later->Find(1)->x, start->Find(1)->x);
  ASSERT_TRUE(client->Send("set 1 0 10 10 0 0 0\n"));
  EXPECT_TRUE(client->PosesUntil([&](const Poses& p) { return p.Find(0)->x > start->Find(0)->x; }));
  EXPECT_TRUE(sim->Alive());
  const std::string err = sim->Stderr();
  EXPECT_NE(err.find("unknown command \"hello\""), std::string::npos) << err;
  EXPECT_NE(err.find("expected 6 fields"), std::string::npos) << err;
  EXPECT_NE(err.find("no robot 7"), std::string::npos) << err;
  EXPECT_NE(err.find("place"), std::string::npos) << err;
}

TEST(SimConformance, AClientThatDisconnectsMidLineChangesNothing) {
  auto sim = SimProcess::Start({"--robots", "2", "--tick-ms", "5"});
  ASSERT_TRUE(sim);
  auto watcher = SimClient::Connect(sim->port());
  ASSERT_TRUE(watcher);
  {
    auto quitter = SimClient::Connect(sim->port());
    ASSERT_TRUE(quitter);
    ASSERT_TRUE(quitter->Send("set 1 0 20 20 1 1 1"));  // no newline: never completed
    quitter->Close();
  }
  ASSERT_TRUE(Eventually([&] {
    return sim->Stderr().find("disconnected; its unfinished message was dropped") !=
           std::string::npos;
  }));
  auto before = watcher->NextPoses();
  ASSERT_TRUE(before);
  for (int i = 0; i < 20; ++i) {
    auto p = watcher->NextPoses();
    ASSERT_TRUE(p);
    EXPECT_EQ(p->Find(0)->x, before->Find(0)->x) << "the half-sent command was applied";
  }
  ASSERT_TRUE(watcher->Send("set 1 1 10 10 0 0 0\n"));
  EXPECT_TRUE(watcher->PosesUntil([&](const Poses& p) { return p.Find(1)->x > before->Find(1)->x; }));
}

TEST(SimConformance, ExtensionsPlaceObstaclePauseResume) {
  auto sim = SimProcess::Start({"--robots", "1", "--tick-ms", "5"});
  ASSERT_TRUE(sim);
  auto client = SimClient::Connect(sim->port());
  ASSERT_TRUE(client);
  ASSERT_TRUE(client->Send("place 0 40 50 0\n"));
  auto placed = client->PosesUntil([](const Poses& p) { return p.Find(0)->x == 40; });
  ASSERT_TRUE(placed);
  EXPECT_EQ(placed->robots[0].ir[dss::kFrontFrontLeft], 12);

  // On the +18° ray with a gap of 2 between the rims: seen at 2, and not listed.
  const double ray = 18 * std::numbers::pi / 180;
  const double reach = 3.7 + 2 + 3.7;
  ASSERT_TRUE(client->Send("obstacle " + std::to_string(40 + reach * std::cos(ray)) + " " +
                           std::to_string(50 + reach * std::sin(ray)) + "\n"));
  auto seen = client->PosesUntil([](const Poses& p) { return p.robots[0].ir[1] < 12; });
  ASSERT_TRUE(seen);
  EXPECT_EQ(seen->robots.size(), 1u);
  EXPECT_NEAR(seen->robots[0].ir[dss::kFrontFrontLeft], 2, 1e-4);
  EXPECT_EQ(seen->robots[0].ir[dss::kFrontRight], 12);
  ASSERT_TRUE(client->Send("obstacle off\n"));
  ASSERT_TRUE(client->PosesUntil([](const Poses& p) { return p.robots[0].ir[1] == 12; }));

  ASSERT_TRUE(client->Send("pause\nstats\n"));
  auto paused_at = client->NextStats();
  ASSERT_TRUE(paused_at);
  ASSERT_TRUE(client->Send("set 1 0 10 10 0 0 0\n"));
  for (int i = 0; i < 10; ++i) {
    auto p = client->NextPoses();
    ASSERT_TRUE(p) << "poses keep coming while paused";
    EXPECT_EQ(p->Find(0)->x, 40) << "nothing moves while paused";
  }
  ASSERT_TRUE(client->Send("stats\n"));
  auto still = client->NextStats();
  ASSERT_TRUE(still);
  EXPECT_EQ(still->ticks, paused_at->ticks);
  ASSERT_TRUE(client->Send("resume\n"));
  EXPECT_TRUE(client->PosesUntil([](const Poses& p) { return p.Find(0)->x > 40; }));
}

TEST(SimConformance, StatsOnRequestAndAtExit) {
  const std::string spawn = WriteSpawnFile("pair.spawn", "40 50 0\n60 50 3.141592653589793\n");
  auto sim = SimProcess::Start({"--spawn-file", spawn, "--tick-ms", "5"});
  ASSERT_TRUE(sim);
  auto client = SimClient::Connect(sim->port());
  ASSERT_TRUE(client);
  ASSERT_TRUE(client->Send("set 2 0 20 20 0 0 0 1 20 20 0 0 0\n"));
  // Head on: they meet and push; wait until they have touched.
  ASSERT_TRUE(client->PosesUntil([](const Poses& p) { return p.Find(1)->x - p.Find(0)->x < 7.5; }));
  ASSERT_TRUE(client->Send("stats\n"));
  auto stats = client->NextStats();
  ASSERT_TRUE(stats);
  EXPECT_GT(stats->ticks, 0);
  EXPECT_EQ(stats->contacts, 1);
  EXPECT_NEAR(stats->min_distance, 7.4, 1e-3);
  std::string out;
  EXPECT_EQ(sim->Terminate(&out), 0);
  auto final_stats = dss::ParseStats(out);
  ASSERT_TRUE(final_stats.ok()) << "stdout at exit: \"" << out << "\"";
  EXPECT_GE(final_stats->ticks, stats->ticks);
  EXPECT_EQ(final_stats->contacts, 1);
}

// Reads `ticks` poses after the first one that differs from the resting
// state, with the same command script applied while paused.
std::vector<std::string> Trajectory(const std::string& tick_ms, int ticks) {
  const std::string spawn =
      WriteSpawnFile("traj.spawn", "20 20 0.3\n50 50 2\n80 30 4\n");
  auto sim = SimProcess::Start({"--spawn-file", spawn, "--tick-ms", tick_ms});
  if (!sim) return {};
  auto client = SimClient::Connect(sim->port());
  if (!client) return {};
  auto rest = client->NextPoses();
  if (!rest) return {};
  // Paused, no tick can fall between the commands: they all take effect
  // before the first step after `resume`.
  client->Send("pause\nset 3 0 20 15 0 0 0 1 -8 12 0 0 0 2 20 20 1 1 1\nobstacle 60 60\nresume\n");
  std::vector<std::string> out;
  while (static_cast<int>(out.size()) < ticks) {
    auto p = client->NextPoses();
    if (!p) return {};
    if (out.empty() && *p == *rest) continue;  // still paused, or before resume
    out.push_back(dss::FormatPoses(*p));
  }
  return out;
}

TEST(SimDeterminism, SameTrajectoryAtFiveAndAtOneHundredMsPerTick) {
  constexpr int kTicks = 25;  // 2.5 s at 100 ms: long enough to hit the walls
  const auto fast = Trajectory("5", kTicks);
  const auto slow = Trajectory("100", kTicks);
  ASSERT_EQ(fast.size(), static_cast<size_t>(kTicks));
  ASSERT_EQ(slow.size(), static_cast<size_t>(kTicks));
  for (int i = 0; i < kTicks; ++i) EXPECT_EQ(fast[static_cast<size_t>(i)], slow[static_cast<size_t>(i)]) << "tick " << i;
  EXPECT_NE(fast.front(), fast.back()) << "the robots actually moved";
}

TEST(SimCli, RejectsBadArgumentsWithAMessage) {
  EXPECT_FALSE(SimProcess::Start({"--robots", "0"}));
  EXPECT_FALSE(SimProcess::Start({"--listen", "nowhere"}));
  EXPECT_FALSE(SimProcess::Start({"--spawn-file", "/nonexistent/spawn"}));
  const std::string spawn = WriteSpawnFile("one.spawn", "50 50 0\n");
  EXPECT_FALSE(SimProcess::Start({"--spawn-file", spawn, "--robots", "2"}));
}

TEST(SimCli, SpawnsOnLotVerticesFacingTheirFirstEdge) {
  WriteSpawnFile("tiny.graph", "3\n10;10\n10;30\n30;30\n1;2\n2;1;3\n3;2\n");
  const std::string lot = WriteSpawnFile("tiny.toml", "graph = \"tiny.graph\"\n");
  auto sim = SimProcess::Start({"--lot", lot, "--spawn", "1,3", "--tick-ms", "5"});
  ASSERT_TRUE(sim);
  auto client = SimClient::Connect(sim->port());
  ASSERT_TRUE(client);
  auto poses = client->NextPoses();
  ASSERT_TRUE(poses);
  ASSERT_EQ(poses->robots.size(), 2u);
  EXPECT_EQ(poses->Find(0)->x, 10);
  EXPECT_EQ(poses->Find(0)->y, 10);
  EXPECT_NEAR(poses->Find(0)->angle_rad, std::numbers::pi / 2, 1e-12);  // towards vertex 2
  EXPECT_EQ(poses->Find(1)->x, 30);
  EXPECT_NEAR(poses->Find(1)->angle_rad, std::numbers::pi, 1e-12);
  EXPECT_FALSE(SimProcess::Start({"--lot", lot, "--spawn", "1,9"})) << "vertex 9 does not exist";
}

}  // namespace
}  // namespace valet::testing
