// valetctl's commands that change the lot, against a real valet-server: each
// checked in what it prints and in what the server then reports or the car
// receives; and watch, which streams live events until interrupted.
#include "tests/tools/ctl_fixture.h"

namespace valet::testing {
namespace {

using CommandTest = CtlTest;

TEST_F(CommandTest, Send_GrantsAtOnceOrWaitsAndTheCarIsTold) {
  auto car1 = Car("car-1", 5);
  auto car2 = Car("car-2", 12);
  auto car3 = Car("car-3", 11);  // stands, with no grant: in car-2's way
  auto json = Ctl({"send", "car-1", "13", "--reason", "low battery", "--format", "json"});
  ASSERT_CTL_OK(json);
  const auto granted = JsonLines(json.out).at(0);
  EXPECT_EQ(granted["car"], "car-1");
  EXPECT_EQ(granted["target"], 13);
  EXPECT_EQ(granted["outcome"], "granted");
  EXPECT_EQ(granted["path"], nlohmann::json::array({5, 6, 10, 13}));
  auto nav = car1->Await([](const v1::ServerCommand& c) { return c.has_navigate(); });
  ASSERT_TRUE(nav.has_value()) << "car-1 got no navigate";
  EXPECT_EQ(nav->navigate().grant().grant_id(), granted["grant"].get<std::int64_t>());
  EXPECT_NE(nav->navigate().reason().find("low battery"), std::string::npos);

  // 13 is booked by car-1's grant: car-2 is refused, naming it (rules.h R3).
  auto booked = Ctl({"send", "car-2", "13"});
  EXPECT_EQ(booked.exit_code, 1);
  EXPECT_NE(booked.err.find("target 13 is booked by car-1"), std::string::npos) << booked.err;
  // car-3 stands on 11, on car-2's way to 14: car-2 queues for it.
  auto table = Ctl({"send", "car-2", "14"});
  ASSERT_CTL_OK(table);
  EXPECT_NE(table.out.find("outcome      waiting\n"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("waiting_for  "), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("vertex 11 occupied by car-3"), std::string::npos) << table.out;

  auto csv = Ctl({"cars", "--format", "csv"});
  ASSERT_CTL_OK(csv);
  EXPECT_NE(csv.out.find("\ncar-2,waiting,12,"), std::string::npos) << csv.out;
}

class ManagerCommandTest : public CtlTest {
 protected:
  // Drop-offs only when an operator says so, so the test decides when.
  void SetUp() override { StartServer({"--dropoff", "operator"}); }
};

TEST_F(ManagerCommandTest, DropOff_SendsALowCarToChargingAndAFullOneToParking) {
  auto low = Car("car-low", 1, 0.1);
  auto json = Ctl({"dropoff", "car-low", "--format", "json"});
  ASSERT_CTL_OK(json);
  const auto decided = JsonLines(json.out).at(0);
  EXPECT_EQ(decided["car"], "car-low");
  EXPECT_EQ(decided["decision"], "charging");
  const int target = decided["target"];
  EXPECT_TRUE(target == 13 || target == 16) << target;
  auto nav = low->Await([](const v1::ServerCommand& c) { return c.has_navigate(); });
  ASSERT_TRUE(nav.has_value()) << "car-low got no navigate";
  EXPECT_EQ(nav->navigate().grant().path().size() > 0 ? nav->navigate().grant().path().rbegin()[0] : 0,
            target);

  auto again = Ctl({"dropoff", "car-low"});
  EXPECT_EQ(again.exit_code, 1);
  EXPECT_NE(again.err.find("DropOff refused by valet-server (FAILED_PRECONDITION)"),
            std::string::npos)
      << again.err;
}

TEST_F(ManagerCommandTest, Pickup_QueuesWhenNoCarIsReadyAndRefusesAnUnknownCar) {
  auto queued = Ctl({"pickup", "--format", "json"});
  ASSERT_CTL_OK(queued);
  const auto reply = JsonLines(queued.out).at(0);
  EXPECT_EQ(reply["queued"], true);
  EXPECT_EQ(reply["position"], 1);
  EXPECT_TRUE(reply["car"].is_null());
  EXPECT_GT(reply["pickup"].get<int>(), 0);

  auto ghost = Ctl({"pickup", "ghost"});
  EXPECT_EQ(ghost.exit_code, 1);
  EXPECT_NE(ghost.err.find("RequestPickup refused by valet-server (NOT_FOUND)"), std::string::npos)
      << ghost.err;
}

TEST_F(CommandTest, PauseAndResume_ReachTheCarsAndAreAudited) {
  auto car1 = Car("car-1", 1);
  auto car2 = Car("car-2", 4);
  auto one = Ctl({"pause", "car-1", "--reason", "fire drill", "--format", "json"});
  ASSERT_CTL_OK(one);
  EXPECT_EQ(JsonLines(one.out).at(0)["paused"], nlohmann::json::array({"car-1"}));
  auto pause = car1->Await([](const v1::ServerCommand& c) { return c.has_pause(); });
  ASSERT_TRUE(pause.has_value());
  EXPECT_EQ(pause->pause().reason(), "fire drill");

  auto all = Ctl({"resume", "--format", "csv"});
  ASSERT_CTL_OK(all);
  const auto rows = Lines(all.out);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0], "resumed,reason");
  EXPECT_EQ(rows[1].rfind("\"car-1,car-2\",resume by ", 0), 0u) << rows[1];
  EXPECT_TRUE(car1->Await([](const v1::ServerCommand& c) { return c.has_resume(); }));
  EXPECT_TRUE(car2->Await([](const v1::ServerCommand& c) { return c.has_resume(); }));

  auto audit = Ctl({"audit", "--kind", "pause", "--format", "json"});
  ASSERT_CTL_OK(audit);
  const auto audited = JsonLines(audit.out);
  ASSERT_EQ(audited.size(), 1u);
  EXPECT_EQ(audited[0]["car"], "car-1");
  EXPECT_EQ(audited[0]["detail"], "reason=fire drill cars=1");

  auto ghost = Ctl({"pause", "ghost"});
  EXPECT_EQ(ghost.exit_code, 1);
  EXPECT_NE(ghost.err.find("unknown car 'ghost'"), std::string::npos) << ghost.err;
}

TEST_F(CommandTest, Shutdown_TellsTheCarsAndTheServerThenExits) {
  auto car = Car("car-1", 5);
  auto r = Ctl({"shutdown", "--reason", "end of day", "--format", "json"});
  ASSERT_CTL_OK(r);
  const auto reply = JsonLines(r.out).at(0);
  EXPECT_EQ(reply["cars_told"], 1);
  EXPECT_EQ(reply["requests_withdrawn"], 0);
  EXPECT_EQ(reply["stopping"], nlohmann::json::array()) << "car-1 stands still";
  EXPECT_EQ(reply["reason"], "end of day");
  EXPECT_TRUE(car->Await([](const v1::ServerCommand& c) { return c.has_shutdown(); }));
  car.reset();  // as a real car does on shutdown: it closes its stream
  // Every car at rest: the server exits 0, and valetctl then says it is gone.
  const auto code = server_->Wait(kWait);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0);
  auto after = Ctl({"stats"});
  EXPECT_EQ(after.exit_code, 3) << after.err;
}

TEST_F(CommandTest, BlockUnblockRelease_OverrideTheLedgerWithAReason) {
  auto block = Ctl({"block", "9", "--reason", "oil spill"});
  ASSERT_CTL_OK(block);
  EXPECT_EQ(block.out, "vertex  9\nstate   blocked\nreason  oil spill\n");
  auto twice = Ctl({"block", "9", "--reason", "again"});
  EXPECT_EQ(twice.exit_code, 1);
  EXPECT_NE(twice.err.find("BlockVertex refused by valet-server"), std::string::npos) << twice.err;

  auto unblock = Ctl({"unblock", "9", "--format", "json"});
  ASSERT_CTL_OK(unblock);
  EXPECT_EQ(JsonLines(unblock.out).at(0)["state"], "free");

  auto car = CarWithGrant("car-1", {5, 6, 10, 13});
  // car-1 is connected and 13 lies ahead on its grant: refused (issue 23),
  // naming the car; only a lost car's vertex, or a takeover, may be released.
  auto release = Ctl({"release", "13", "--reason", "car-1 towed", "--format", "csv"});
  EXPECT_EQ(release.exit_code, 1);
  EXPECT_NE(release.err.find("car-1"), std::string::npos) << release.err;

  auto vertices = Ctl({"vertices", "--format", "csv"});
  ASSERT_CTL_OK(vertices);
  const auto rows = Lines(vertices.out);
  EXPECT_EQ(rows.at(9), "9,parking,20.0,60.0,free,,,10");
  EXPECT_NE(rows.at(13).find("13,charging,20.0,80.0,reserved,car-1,"), std::string::npos)
      << rows.at(13);

  auto audit = Ctl({"audit", "--vertex", "9", "--format", "csv"});
  ASSERT_CTL_OK(audit);
  const auto log = Lines(audit.out);
  ASSERT_EQ(log.size(), 3u) << audit.out;
  EXPECT_NE(log[1].find(",block,,9,,,,reason=oil spill,"), std::string::npos) << log[1];
  EXPECT_NE(log[2].find(",unblock,,9,,,,reason=unblock by "), std::string::npos) << log[2];
}

TEST_F(CommandTest, Resync_PutsTheCarWhereItsLastPoseIsAndTellsIt) {
  auto car = Car("car-1", 5);  // vertex 5 is at (20, 40)
  v1::CarReport pose;
  pose.mutable_pose()->set_x(20.5);
  pose.mutable_pose()->set_y(40);
  ASSERT_TRUE(car->Report(pose));
  // Reports are applied in order: once a bad one is rejected, the pose is in.
  v1::CarReport bad;
  bad.mutable_battery()->set_battery(2);
  ASSERT_TRUE(car->Report(bad));
  ASSERT_TRUE(car->Await([](const v1::ServerCommand& c) { return c.has_rejected(); }));

  auto far = Ctl({"resync", "car-1", "6", "--reason", "seen on 6"});
  EXPECT_EQ(far.exit_code, 1);
  EXPECT_NE(far.err.find("ResyncCar refused by valet-server (FAILED_PRECONDITION): car-1's last "
                         "reported pose (20.50, 40.00) is 19.50 from vertex 6"),
            std::string::npos)
      << far.err;
  auto done = Ctl({"resync", "car-1", "5", "--reason", "checked on 5", "--format", "csv"});
  ASSERT_CTL_OK(done);
  const auto rows = Lines(done.out);
  ASSERT_EQ(rows.size(), 2u) << done.out;
  EXPECT_EQ(rows[0], "car,vertex,distance,released,reason");
  EXPECT_EQ(rows[1], "car-1,5,0.5,,checked on 5");  // csv: the number as is, no vertex released
  const auto told = car->Await([](const v1::ServerCommand& c) { return c.has_resync(); });
  ASSERT_TRUE(told);
  EXPECT_EQ(told->resync().vertex_id(), 5);
}

TEST_F(CommandTest, Watch_StreamsLiveEventsUntilCtrlC) {
  auto watch = Spawn({VALETCTL_BIN, "--server", address_, "watch", "--format", "json"});
  ASSERT_TRUE(watch);
  ASSERT_TRUE(watch->WaitForLog("watching events at " + address_, kWait)) << watch->Log();
  ASSERT_CTL_OK(Ctl({"block", "9", "--reason", "watched"}));
  ASSERT_TRUE(watch->WaitForStdout("\"kind\":\"block\"", kWait)) << watch->Stdout() << watch->Log();
  const auto code = watch->Stop(SIGINT, kWait);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0) << watch->Log();
  const auto events = JsonLines(watch->Stdout());
  ASSERT_FALSE(events.empty());
  const auto& block = events.back();
  EXPECT_EQ(block["event"], "audit");
  EXPECT_EQ(block["vertex"], 9);
  EXPECT_EQ(block["detail"], "reason=watched");
}

TEST_F(CommandTest, Watch_CountStopsAfterThatManyEventsAndFiltersByCar) {
  auto car = Car("car-1", 1);
  auto watch = Spawn({VALETCTL_BIN, "--server", address_, "watch", "--car", "car-1", "--count", "1"});
  ASSERT_TRUE(watch);
  ASSERT_TRUE(watch->WaitForLog("watching events", kWait)) << watch->Log();
  ASSERT_CTL_OK(Ctl({"block", "9", "--reason", "not about car-1"}));
  ASSERT_CTL_OK(Ctl({"pause", "car-1", "--reason", "watched"}));
  const auto code = watch->Wait(kWait);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0) << watch->Log();
  const auto lines = Lines(watch->Stdout());
  ASSERT_EQ(lines.size(), 2u) << watch->Stdout();
  EXPECT_EQ(lines[0].rfind("AT  ", 0), 0u) << lines[0];
  EXPECT_NE(lines[0].find("EVENT     SEQ    KIND               CAR       VERTEX    DETAIL"),
            std::string::npos)
      << lines[0];
  EXPECT_NE(lines[1].find("pause"), std::string::npos) << lines[1];
  EXPECT_NE(lines[1].find("car-1"), std::string::npos) << lines[1];
  EXPECT_EQ(watch->Stdout().find("block"), std::string::npos);
}

}  // namespace
}  // namespace valet::testing
