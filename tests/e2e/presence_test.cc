// Where robots can be, with real processes on valet-sim (issues 22 and 23):
// a second valet-car process claiming a car is refused and exits while the
// first keeps driving; a car killed and restarted on the same robot resumes
// at once; an operator's ForceRelease under a standing car, then a SendCar
// of another car to that spot, can no longer bring two robots together.
// TearDown checks for every test: no two robots closer than two radii, no
// contact, and the audit log replays.
#include <chrono>

#include "tests/e2e/lot_harness.h"

namespace valet::testing {
namespace {

using namespace std::chrono_literals;

class PresenceTest : public LotHarness {
 protected:
  std::unique_ptr<v1::Admin::Stub> Admin() {
    return v1::Admin::NewStub(
        grpc::CreateChannel(server_address(), grpc::InsecureChannelCredentials()));
  }
  std::size_t AuditRows(const std::string& kind, const std::string& car) {
    std::size_t n = 0;
    for (const auto& e : events().Audit()) n += e.kind() == kind && e.car_id() == car;
    return n;
  }
};

TEST_F(PresenceTest, SecondProcessForOneCarExitsAndTheFirstKeepsDriving) {
  // The copied configuration: robot 0 on spot 2, robot 1 on spot 3.
  StartLot({OnVertex(2, 1.571), OnVertex(3, 1.571)});
  StartCar(0, {"car-x"});
  const auto welcomed = FindCar("car-x");
  ASSERT_TRUE(welcomed);

  std::string log;
  const auto started = std::chrono::steady_clock::now();
  auto second = LaunchCar(1, {"car-x"}, &log);
  ASSERT_TRUE(second);
  const std::optional<int> code = second->Wait(kLong);
  const auto took = std::chrono::duration_cast<std::chrono::milliseconds>(
      std::chrono::steady_clock::now() - started);
  ASSERT_TRUE(code.has_value()) << "the second car-x process kept running\n" << second->Log();
  EXPECT_EQ(*code, 4) << second->Log();  // client/README.md: refused as a duplicate
  RecordProperty("second_process_exit_ms", static_cast<int>(took.count()));
  std::cerr << "second car-x process: exit " << *code << " after " << took.count()
            << " ms from its start (GetMap, first pose, hello, refusal)\n";
  const std::string said = second->Log();
  EXPECT_NE(said.find("event=refused car=car-x code=ALREADY_EXISTS exit=4"), std::string::npos)
      << said;
  EXPECT_NE(said.find("robot 0 on vertex 2"), std::string::npos) << said;
  EXPECT_NE(said.find("wheels_zeroed=true"), std::string::npos) << said;

  // The first one is untouched and drives a mission; robot 1 stays put.
  const auto still = FindCar("car-x");
  ASSERT_TRUE(still);
  EXPECT_EQ(still->session_id(), welcomed->session_id());
  EXPECT_EQ(still->epoch(), welcomed->epoch());
  ASSERT_TRUE(SendCar("car-x", 5).ok()) << Logs();
  EXPECT_TRUE(RestsAt("car-x", 5)) << Logs();
  EXPECT_TRUE(RobotAtRest(1));
  // What the audit says about it: one refusal row, no resync.
  EXPECT_EQ(AuditRows("duplicate_refused", "car-x"), 1u) << events().Describe();
  EXPECT_EQ(AuditRows("resync", "car-x"), 0u) << events().Describe();
}

TEST_F(PresenceTest, KilledAndRestartedOnTheSameRobotResumesAtOnce) {
  StartLot({OnVertex(2, 1.571), OnVertex(3, 1.571)});
  StartCar(0, {"car-a"});
  KillCar("car-a");
  // Started again at once, whether or not the server has seen the old stream end.
  const auto restarted = std::chrono::steady_clock::now();
  StartCar(0, {"car-a"});
  const auto took = std::chrono::duration_cast<std::chrono::milliseconds>(
      std::chrono::steady_clock::now() - restarted);
  std::cerr << "restarted car-a connected after " << took.count() << " ms\n";
  ASSERT_TRUE(events().WaitAudit("resync", "car-a")) << Logs();
  auto car = FindCar("car-a");
  ASSERT_TRUE(car);
  EXPECT_EQ(std::vector<std::int32_t>(car->holds().begin(), car->holds().end()),
            (std::vector<std::int32_t>{2}))
      << "nothing left in doubt by its own restart";
  ASSERT_TRUE(SendCar("car-a", 5).ok()) << Logs();
  EXPECT_TRUE(RestsAt("car-a", 5)) << Logs();
}

TEST_F(PresenceTest, ForceReleaseUnderAStandingCarThenSendCarCannotBringTwoRobotsTogether) {
  StartLot({OnVertex(2, 1.571), OnVertex(3, 1.571)});
  StartCar(0, {"car-0"});
  StartCar(1, {"car-1"});
  auto admin = Admin();
  {
    grpc::ClientContext ctx;
    v1::ForceReleaseRequest r;
    r.set_vertex_id(2);
    r.set_reason("probe");
    v1::ForceReleaseReply reply;
    const grpc::Status s = admin->ForceRelease(&ctx, r, &reply);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::FAILED_PRECONDITION) << s.error_message();
    EXPECT_NE(s.error_message().find("vertex 2 is occupied by car-0, which is connected"),
              std::string::npos)
        << s.error_message();
  }
  // car-1 to spot 2: refused or queued, never granted while car-0 stands there.
  v1::SendCarReply sent;
  const grpc::Status s = SendCar("car-1", 2, &sent);
  const bool queued = s.ok();
  if (queued) {
    EXPECT_TRUE(sent.waiting()) << "car-1 was granted spot 2 under car-0's robot";
  } else {
    EXPECT_EQ(s.error_code(), grpc::StatusCode::FAILED_PRECONDITION) << s.error_message();
  }
  EXPECT_TRUE(RobotAtRest(1)) << "car-1 drove towards car-0";
  // car-0 leaves; then car-1 gets the spot.
  ASSERT_TRUE(SendCar("car-0", 5).ok()) << Logs();
  EXPECT_TRUE(RestsAt("car-0", 5)) << Logs();
  if (!queued) {
    ASSERT_TRUE(SendCar("car-1", 2).ok()) << Logs();
  }
  EXPECT_TRUE(RestsAt("car-1", 2)) << Logs();
}

}  // namespace
}  // namespace valet::testing
