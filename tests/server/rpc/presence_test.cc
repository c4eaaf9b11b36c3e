// Where robots can physically be, against a real server (rules.h P1-P5,
// issues 22 and 23): one live process per car, a resync never frees a vertex
// a robot may stand on, an operator takes a car over, and ForceRelease never
// frees a vertex under a connected car. seed-16 edges: 1-6 2-6 5-6 6-7 6-10
// 3-7 4-7 7-8 7-10 9-10 10-11 10-13 10-14 11-12 11-15 11-16.
#include "tests/server/rpc/rpc_fixture.h"

namespace valet::testing {
namespace {

class PresenceTest : public RpcTest {
 protected:
  void SetUp() override { StartServer(); }

  // A car process: its own instance id, heartbeats like valet-car.
  std::unique_ptr<CarClient> Process(const std::string& car, std::int32_t vertex,
                                     std::int32_t robot, const std::string& instance,
                                     grpc::Status* opened) {
    auto client = std::make_unique<CarClient>(channel_, car);
    *opened = client->Open(vertex, 0.8, robot, instance);
    if (opened->ok()) client->StartHeartbeats();
    return client;
  }
  std::unique_ptr<CarClient> LiveProcess(const std::string& car, std::int32_t vertex,
                                         std::int32_t robot, const std::string& instance) {
    grpc::Status opened;
    auto client = Process(car, vertex, robot, instance, &opened);
    EXPECT_TRUE(opened.ok()) << car << ": " << opened.error_message();
    return client;
  }
  grpc::Status Hello(const std::string& car, std::int32_t vertex, std::int32_t robot,
                     const std::string& instance) {
    CarClient client(channel_, car);
    return client.Open(vertex, 0.8, robot, instance);
  }

  grpc::Status ForceRelease(std::int32_t v, const std::string& reason,
                            v1::ForceReleaseReply* reply) {
    grpc::ClientContext ctx;
    v1::ForceReleaseRequest r;
    r.set_vertex_id(v);
    r.set_reason(reason);
    return admin_->ForceRelease(&ctx, r, reply);
  }
  grpc::Status TakeOver(const std::string& car, const std::string& reason,
                        v1::TakeOverCarReply* reply) {
    grpc::ClientContext ctx;
    v1::TakeOverCarRequest r;
    r.set_car_id(car);
    r.set_reason(reason);
    return admin_->TakeOverCar(&ctx, r, reply);
  }
  std::vector<v1::AuditEvent> AuditOf(const std::string& kind) {
    v1::QueryAuditRequest q;
    q.set_kind(kind);
    return Audit(q);
  }
};

TEST_F(PresenceTest, DuplicateHello_IsRefusedNamingTheLiveSessionWhichKeepsItsEpochAndHolds) {
  auto a = LiveProcess("car-x", 2, 0, "process-a");
  const auto before = Cars()["car-x"];
  // The copied configuration: another robot on another spot.
  const grpc::Status dup = Hello("car-x", 3, 1, "process-b");
  EXPECT_RPC_ERROR(dup, ALREADY_EXISTS, "car-x already has a live session: robot 0 on vertex 2");
  EXPECT_NE(dup.error_message().find("this hello is from robot 1 on vertex 3"), std::string::npos)
      << dup.error_message();
  EXPECT_NE(dup.error_message().find("valetctl takeover car-x"), std::string::npos)
      << dup.error_message();
  // The same robot elsewhere, and another robot on the car's own vertex.
  EXPECT_RPC_ERROR(Hello("car-x", 3, 0, "process-b"), ALREADY_EXISTS, "robot 0 on vertex 2");
  EXPECT_RPC_ERROR(Hello("car-x", 2, 1, "process-b"), ALREADY_EXISTS, "robot 0 on vertex 2");
  // No instance id at all (grpcurl, an old client) is another process too.
  EXPECT_RPC_ERROR(Hello("car-x", 3, 1, ""), ALREADY_EXISTS, "robot 0 on vertex 2");
  // Retried the way the flapping processes did: refused every time.
  for (int i = 0; i < 20; ++i) {
    EXPECT_RPC_ERROR(Hello("car-x", 3, 1, "process-b"), ALREADY_EXISTS, "robot 0 on vertex 2");
  }

  // The live session is untouched: same session, epoch and holds; it works.
  const auto after = Cars()["car-x"];
  EXPECT_EQ(after.session_id(), a->session());
  EXPECT_EQ(after.epoch(), before.epoch());
  EXPECT_EQ(after.robot_id(), 0);
  auto v = Vertices();
  EXPECT_EQ(v[2].state(), v1::VERTEX_OCCUPIED);
  EXPECT_EQ(v[2].holder(), "car-x");
  EXPECT_EQ(v[3].state(), v1::VERTEX_FREE);
  v1::ReservePathReply r;
  EXPECT_TRUE(a->ReservePath({2, 6, 5}, false, &r).ok());
  // No resync happened, and the refusals were audited once per cause (robot
  // and vertex: three), not once per hello (24).
  EXPECT_TRUE(AuditOf("resync").empty());
  const auto refusals = AuditOf("duplicate_refused");
  EXPECT_EQ(refusals.size(), 3u);
  ASSERT_FALSE(refusals.empty());
  EXPECT_EQ(refusals[0].car_id(), "car-x");
  EXPECT_EQ(refusals[0].vertex_id(), 3);
  EXPECT_EQ(refusals[0].detail(), "robot=1 live_robot=0 live_vertex=2 live_epoch=1");
}

TEST_F(PresenceTest, Restart_SameRobotOnItsVertexTakesOverAndTheReplacedProcessMayNotReturn) {
  auto a = LiveProcess("car-x", 2, 0, "process-a");
  // kill -9 and start again, before the server noticed: same robot, same vertex.
  auto b = LiveProcess("car-x", 2, 0, "process-b");
  EXPECT_TRUE(b->welcome().resumed());
  EXPECT_EQ(b->epoch(), a->epoch() + 1);
  EXPECT_TRUE(a->AwaitEnd()) << "the replaced stream must be ended";
  // The old process reconnects: it was replaced, so it must stop.
  EXPECT_RPC_ERROR(Hello("car-x", 2, 0, "process-a"), ABORTED,
                   "was replaced by a newer session of car-x (robot 0 on vertex 2, epoch 2)");
  EXPECT_EQ(Cars()["car-x"].session_id(), b->session());
  // The new process's own reconnect (same instance) is welcome.
  b->Cut();
  auto b2 = LiveProcess("car-x", 2, 0, "process-b");
  EXPECT_TRUE(b2->welcome().resumed());
  EXPECT_EQ(Vertices()[2].state(), v1::VERTEX_OCCUPIED);
}

TEST_F(PresenceTest, Resync_ElsewhereKeepsTheOldSpotQuarantinedUntilAnOperatorConfirms) {
  auto a = LiveProcess("car-x", 2, 0, "process-a");
  auto other = LiveProcess("car-y", 5, 1, "process-y");
  a->Cut();
  ASSERT_TRUE(Eventually([&] { return Cars()["car-x"].state() == v1::CAR_LOST; }));
  // Not live any more: another robot's process may say hello for car-x...
  auto b = LiveProcess("car-x", 3, 1, "process-b");
  EXPECT_TRUE(b->welcome().resumed());
  // ...but robot 0 may still stand on 2: it stays held, in doubt.
  auto v = Vertices();
  EXPECT_EQ(v[2].state(), v1::VERTEX_QUARANTINED);
  EXPECT_EQ(v[2].holder(), "car-x");
  EXPECT_EQ(v[3].state(), v1::VERTEX_OCCUPIED);
  const auto resync = AuditOf("resync");
  ASSERT_EQ(resync.size(), 1u);
  EXPECT_EQ(resync[0].detail(), "epoch=2 robot=1 in_doubt=2");
  v1::ReservePathReply r;
  EXPECT_EQ(other->ReservePath({5, 6, 2}, false, &r).error_code(),
            grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_RPC_ERROR(b->ReservePath({3, 7, 6, 2}, false, &r), FAILED_PRECONDITION,
                   "vertex 2 is in doubt");
  EXPECT_RPC_ERROR(b->Release(2), FAILED_PRECONDITION, "vertex 2 is in doubt");
  // The operator confirms nobody is on 2.
  v1::ForceReleaseReply fr;
  ASSERT_TRUE(ForceRelease(2, "checked: spot 2 is empty", &fr).ok());
  EXPECT_EQ(fr.was_holder(), "car-x");
  EXPECT_EQ(Vertices()[2].state(), v1::VERTEX_FREE);
  EXPECT_TRUE(other->ReservePath({5, 6, 2}, false, &r).ok());
}

TEST_F(PresenceTest, TakeOver_EndsTheLiveSessionFencesItsProcessAndKeepsItsHoldsInDoubt) {
  auto a = LiveProcess("car-x", 2, 0, "process-a");
  EXPECT_EQ(Hello("car-x", 3, 1, "process-b").error_code(), grpc::StatusCode::ALREADY_EXISTS);
  v1::TakeOverCarReply taken;
  EXPECT_RPC_ERROR(TakeOver("car-x", "", &taken), INVALID_ARGUMENT, "reason is required");
  EXPECT_RPC_ERROR(TakeOver("ghost", "x", &taken), NOT_FOUND, "unknown car 'ghost'");
  ASSERT_TRUE(TakeOver("car-x", "robot 1 is the real car-x", &taken).ok());
  EXPECT_EQ(taken.ended_session_id(), a->session());
  EXPECT_EQ(taken.robot_id(), 0);
  EXPECT_EQ(std::vector<std::int32_t>(taken.in_doubt().begin(), taken.in_doubt().end()),
            (std::vector<std::int32_t>{2}));
  EXPECT_TRUE(a->AwaitEnd());
  EXPECT_EQ(Vertices()[2].state(), v1::VERTEX_QUARANTINED);
  // The old process may not come back; the refused one is welcome now.
  EXPECT_RPC_ERROR(Hello("car-x", 2, 0, "process-a"), ABORTED,
                   "was taken over by an operator: robot 1 is the real car-x");
  auto b = LiveProcess("car-x", 3, 1, "process-b");
  EXPECT_TRUE(b->welcome().resumed());
  auto v = Vertices();
  EXPECT_EQ(v[2].state(), v1::VERTEX_QUARANTINED);
  EXPECT_EQ(v[3].state(), v1::VERTEX_OCCUPIED);
  const auto rows = AuditOf("takeover");
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].detail(),
            "reason=robot 1 is the real car-x session=" + a->session() + " robot=0");
  EXPECT_EQ(AuditOf("in_doubt").size(), 1u);
}

TEST_F(PresenceTest, ForceRelease_UnderAConnectedStandingCarIsRefusedAndTheSpotStaysOccupied) {
  auto a = LiveProcess("car-0", 2, 0, "process-0");
  auto b = LiveProcess("car-1", 3, 1, "process-1");
  v1::ForceReleaseReply fr;
  const grpc::Status refused = ForceRelease(2, "probe", &fr);
  EXPECT_RPC_ERROR(refused, FAILED_PRECONDITION,
                   "vertex 2 is occupied by car-0, which is connected (not lost): its robot "
                   "stands there");
  EXPECT_NE(refused.error_message().find("pause it (Admin.Pause)"), std::string::npos)
      << refused.error_message();
  EXPECT_NE(refused.error_message().find("send it elsewhere (Admin.SendCar)"), std::string::npos)
      << refused.error_message();
  auto v = Vertices();
  EXPECT_EQ(v[2].state(), v1::VERTEX_OCCUPIED);
  EXPECT_EQ(v[2].holder(), "car-0");
  // The next step: another car to that spot is not granted.
  v1::ReservePathReply r;
  EXPECT_EQ(b->ReserveTarget(2, false, &r).error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_TRUE(AuditOf("force_release").empty());
}

TEST_F(PresenceTest, ForceRelease_AheadOfADrivingCarIsRefusedAndItsGrantIntact) {
  auto a = LiveProcess("car-0", 1, 0, "process-0");
  v1::ReservePathReply granted;
  ASSERT_TRUE(a->ReservePath({1, 6, 10, 14}, false, &granted).ok());
  v1::ForceReleaseReply fr;
  EXPECT_RPC_ERROR(ForceRelease(10, "probe", &fr), FAILED_PRECONDITION,
                   "vertex 10 is reserved ahead of car-0 on its grant " +
                       std::to_string(granted.grant().grant_id()) +
                       " (path 1,6,10,14), and car-0 is connected (not lost)");
  grpc::ClientContext ctx;
  v1::ListGrantsReply grants;
  ASSERT_TRUE(admin_->ListGrants(&ctx, {}, &grants).ok());
  ASSERT_EQ(grants.grants_size(), 1);
  EXPECT_EQ(std::vector<std::int32_t>(grants.grants(0).path().begin(),
                                      grants.grants(0).path().end()),
            (std::vector<std::int32_t>{1, 6, 10, 14}));
  EXPECT_EQ(Vertices()[10].state(), v1::VERTEX_RESERVED);
  EXPECT_TRUE(a->Drive(granted.grant()).ok());  // and it drives on
  EXPECT_TRUE(AuditOf("force_release").empty());
}

TEST_F(PresenceTest, ForceRelease_OfALostCarWorksAsBefore) {
  auto a = LiveProcess("car-0", 1, 0, "process-0");
  v1::ReservePathReply granted;
  ASSERT_TRUE(a->ReservePath({1, 6, 5}, false, &granted).ok());
  a->Cut();
  ASSERT_TRUE(Eventually([&] { return Vertices()[6].state() == v1::VERTEX_QUARANTINED; }));
  v1::ForceReleaseReply fr;
  ASSERT_TRUE(ForceRelease(6, "car-0 towed away", &fr).ok());
  EXPECT_EQ(fr.was_holder(), "car-0");
  EXPECT_EQ(Vertices()[6].state(), v1::VERTEX_FREE);
  const auto rows = AuditOf("force_release");
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].detail(), "was=quarantined reason=car-0 towed away");
}

}  // namespace
}  // namespace valet::testing
