// valet.v1.Fleet against a real server: sessions, reservations (fail-fast
// and waiting), reports, fencing, lost cars. seed-16 edges: 1-6 2-6 5-6 6-7
// 6-10 3-7 4-7 7-8 7-10 9-10 10-11 10-13 10-14 11-12 11-15 11-16;
// intersections 6 7 10 11 have no role.
#include <future>
#include <vector>

#include "tests/server/rpc/rpc_fixture.h"

namespace valet::testing {
namespace {

class FleetTest : public RpcTest {
 protected:
  void SetUp() override { StartServer(); }

  v1::Grant Reserve(CarClient& car, const std::vector<std::int32_t>& path) {
    v1::ReservePathReply reply;
    grpc::Status s = car.ReservePath(path, false, &reply);
    EXPECT_TRUE(s.ok()) << s.error_message();
    return reply.grant();
  }
};

std::vector<std::int32_t> PathOf(const v1::Grant& g) { return {g.path().begin(), g.path().end()}; }

TEST_F(FleetTest, Drive_WelcomesANewCarWithSessionEpochAndPolicy) {
  auto car = Car("car-a", 1);
  EXPECT_EQ(car->epoch(), 1);
  EXPECT_FALSE(car->welcome().resumed());
  EXPECT_EQ(car->session().size(), 32u);
  EXPECT_DOUBLE_EQ(car->welcome().policy().heartbeat_timeout_s(), 3.0);
  EXPECT_EQ(car->welcome().heartbeat_interval_ms(), 1000);
  auto v = Vertices();
  EXPECT_EQ(v[1].state(), v1::VERTEX_OCCUPIED);
  EXPECT_EQ(v[1].holder(), "car-a");
}

// What a car reads before its hello: the geometry and policy the operator
// sees, and nothing about who holds what.
TEST_F(FleetTest, GetMap_GivesTheLotsGeometryAndPolicyButNoHolder) {
  auto car = Car("car-a", 1);  // so that vertex 1 has a holder to leave out
  auto stub = v1::Fleet::NewStub(channel_);
  grpc::ClientContext ctx;
  v1::GetMapReply map;
  ASSERT_TRUE(stub->GetMap(&ctx, {}, &map).ok());
  EXPECT_EQ(map.lot_name(), "seed-16");
  EXPECT_DOUBLE_EQ(map.policy().heartbeat_timeout_s(), 3.0);
  EXPECT_GT(map.policy().vertex_radius(), 0.0);
  grpc::ClientContext lot_ctx;
  v1::GetLotReply lot;
  ASSERT_TRUE(admin_->GetLot(&lot_ctx, {}, &lot).ok());
  EXPECT_DOUBLE_EQ(map.policy().vertex_radius(), lot.policy().vertex_radius());

  auto listed = Vertices();
  ASSERT_EQ(map.vertices_size(), 16);
  std::int32_t previous = 0;
  for (const v1::MapVertex& v : map.vertices()) {
    EXPECT_GT(v.vertex_id(), previous) << "not in ascending id order";
    previous = v.vertex_id();
    ASSERT_TRUE(listed.count(v.vertex_id())) << v.vertex_id();
    const v1::VertexInfo& info = listed[v.vertex_id()];
    EXPECT_EQ(v.role(), info.role()) << v.vertex_id();
    EXPECT_DOUBLE_EQ(v.x(), info.x()) << v.vertex_id();
    EXPECT_DOUBLE_EQ(v.y(), info.y()) << v.vertex_id();
    EXPECT_EQ(std::vector<std::int32_t>(v.neighbours().begin(), v.neighbours().end()),
              std::vector<std::int32_t>(info.neighbours().begin(), info.neighbours().end()))
        << v.vertex_id();
  }
  // The operator sees vertex 1's holder; a car's map has no field to carry it.
  EXPECT_EQ(listed[1].holder(), "car-a");
  for (const char* operator_only : {"holder", "grant_id", "state"}) {
    EXPECT_EQ(v1::MapVertex::descriptor()->FindFieldByName(operator_only), nullptr) << operator_only;
  }
}

TEST_F(FleetTest, Drive_RefusesAFirstMessageThatIsNotHello) {
  auto stub = v1::Fleet::NewStub(channel_);
  grpc::ClientContext ctx;
  auto stream = stub->Drive(&ctx);
  v1::CarReport beat;
  beat.mutable_heartbeat();
  stream->Write(beat);
  stream->WritesDone();
  v1::ServerCommand ignored;
  while (stream->Read(&ignored)) {
  }
  EXPECT_RPC_ERROR(stream->Finish(), INVALID_ARGUMENT, "the first Drive message must be hello");
}

TEST_F(FleetTest, Drive_RefusesAVertexAnotherCarStandsOnAndBadHellos) {
  auto a = Car("car-a", 1);
  CarClient b(channel_, "car-b");
  EXPECT_RPC_ERROR(b.Open(1), FAILED_PRECONDITION, "vertex 1 is occupied by car-a");
  CarClient bad_id(channel_, "#x");
  EXPECT_RPC_ERROR(bad_id.Open(2), INVALID_ARGUMENT, "hello.car_id '#x' is invalid");
  CarClient bad_battery(channel_, "car-c");
  EXPECT_RPC_ERROR(bad_battery.Open(2, 1.5), INVALID_ARGUMENT, "battery must be a fraction");
  CarClient nowhere(channel_, "car-d");
  EXPECT_RPC_ERROR(nowhere.Open(99), INVALID_ARGUMENT, "unknown vertex 99");
}

TEST_F(FleetTest, ReservePath_GrantsAnExplicitPathWhole) {
  auto car = Car("car-a", 1);
  v1::Grant g = Reserve(*car, {1, 6, 10, 14});
  EXPECT_EQ(PathOf(g), (std::vector<std::int32_t>{1, 6, 10, 14}));
  EXPECT_GT(g.grant_id(), 0);
  EXPECT_EQ(g.epoch(), car->epoch());
  auto v = Vertices();
  for (int id : {6, 10, 14}) {
    EXPECT_EQ(v[id].state(), v1::VERTEX_RESERVED) << id;
    EXPECT_EQ(v[id].holder(), "car-a");
    EXPECT_EQ(v[id].grant_id(), g.grant_id());
  }
}

TEST_F(FleetTest, ReservePath_PlansAPathToATargetAroundStandingCars) {
  auto a = Car("car-a", 1);
  v1::ReservePathReply reply;
  ASSERT_TRUE(a->ReserveTarget(14, false, &reply).ok());
  EXPECT_EQ(PathOf(reply.grant()), (std::vector<std::int32_t>{1, 6, 10, 14}));
}

TEST_F(FleetTest, ReservePath_RejectsMalformedRequestsSayingWhatToFix) {
  auto a = Car("car-a", 1);
  v1::ReservePathReply r;
  EXPECT_RPC_ERROR(a->ReservePath({1, 10}, false, &r), INVALID_ARGUMENT, "no edge from 1 to 10");
  EXPECT_RPC_ERROR(a->ReservePath({1, 99}, false, &r), INVALID_ARGUMENT, "unknown vertex 99");
  EXPECT_RPC_ERROR(a->ReservePath({1, 6}, false, &r), INVALID_ARGUMENT, "has no role");
  EXPECT_RPC_ERROR(a->ReservePath({1, 6, 1}, false, &r), INVALID_ARGUMENT, "twice");
  EXPECT_RPC_ERROR(a->ReserveTarget(99, false, &r), INVALID_ARGUMENT, "unknown target vertex 99");
  EXPECT_RPC_ERROR(a->ReserveTarget(10, false, &r), INVALID_ARGUMENT, "intersection");
  EXPECT_RPC_ERROR(a->Reserve({}, &r, 5s), INVALID_ARGUMENT, "set target_vertex_id");
  EXPECT_RPC_ERROR(a->ReservePath({2, 6, 5}, false, &r), FAILED_PRECONDITION,
                   "a path must start where the car stands");
  ASSERT_TRUE(a->ReservePath({1, 6, 5}, false, &r).ok());
  EXPECT_RPC_ERROR(a->ReservePath({1, 6, 2}, false, &r), FAILED_PRECONDITION, "already has grant");
}

TEST_F(FleetTest, ReservePath_FailFastConflictNamesTheHolder) {
  // car-a stands on 6 with no grant through it: a conflict under both rule
  // sets (a pipelined grant follows only a car driving away, rules.h F1).
  auto a = Car("car-a", 6);
  auto b = Car("car-b", 2);
  v1::ReservePathReply r;
  EXPECT_RPC_ERROR(b->ReservePath({2, 6, 5}, false, &r), FAILED_PRECONDITION,
                   "vertex 6 occupied by car-a");
}

// The lot's other rule set: whole-path grants (rules.h R2, pipelining = false).
class WholePathFleetTest : public FleetTest {
 protected:
  void SetUp() override { StartServer(LotWithPipelining("seed-16", false)); }
};

TEST_F(WholePathFleetTest, ReservePath_FailFastConflictNamesTheReservingCar) {
  auto a = Car("car-a", 1);
  auto b = Car("car-b", 2);
  Reserve(*a, {1, 6, 10, 14});
  v1::ReservePathReply r;
  EXPECT_RPC_ERROR(b->ReservePath({2, 6, 5}, false, &r), FAILED_PRECONDITION,
                   "vertex 6 reserved by car-a");
}

TEST_F(FleetTest, ReservePath_TargetOccupiedByAnotherCarIsNotGrantedFailFast) {
  auto a = Car("car-a", 14);
  auto b = Car("car-b", 1);
  v1::ReservePathReply r;
  // Refused at the door whether or not it would wait (rules.h R3, target booking).
  EXPECT_RPC_ERROR(b->ReserveTarget(14, false, &r), FAILED_PRECONDITION,
                   "car-a is parked on 14 with no grant or request taking it away");
  EXPECT_RPC_ERROR(b->ReserveTarget(14, true, &r), FAILED_PRECONDITION,
                   "car-a is parked on 14");
}

TEST_F(FleetTest, ReservePath_WaitingRequestIsGrantedOnceTheHolderMovesOn) {
  auto a = Car("car-a", 6);  // standing, with no grant through 6: car-b waits
  auto b = Car("car-b", 2);
  auto waiting = std::async(std::launch::async, [&] {
    v1::ReservePathReply r;
    grpc::Status s = b->ReservePath({2, 6, 10, 14}, true, &r, 30s);
    return std::make_pair(s, r);
  });
  ASSERT_TRUE(Eventually([&] { return Cars()["car-b"].state() == v1::CAR_WAITING; }));
  // While it waits, car-b holds nothing but where it stands (invariant 3).
  EXPECT_EQ(Cars()["car-b"].holds_size(), 1);
  // Pipelined, car-b may be granted as soon as car-a's way off 6 is; whole-
  // path, once car-a has left it. Either way its grant comes.
  ASSERT_TRUE(a->Drive(Reserve(*a, {6, 5})).ok());  // arrive 5, leave 6
  auto [status, reply] = waiting.get();
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_TRUE(reply.waited());
  EXPECT_EQ(PathOf(reply.grant()), (std::vector<std::int32_t>{2, 6, 10, 14}));
  ASSERT_EQ(reply.waited_for_size(), 1);
  EXPECT_EQ(reply.waited_for(0).vertex_id(), 6);
  EXPECT_EQ(reply.waited_for(0).holder(), "car-a");
}

TEST_F(FleetTest, ReservePath_WaitPastItsDeadlineIsDeadlineExceededAndWithdrawn) {
  auto a = Car("car-a", 6);  // standing on 6, and it never moves
  auto b = Car("car-b", 2);
  v1::ReservePathReply r;
  const grpc::Status s = b->ReservePath({2, 6, 10, 14}, true, &r, 700ms);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << s.error_message();
  // The server withdraws it once the deadline passes; the audit says why.
  v1::QueryAuditRequest q;
  q.set_car_id("car-b");
  q.set_kind("withdraw");
  std::vector<v1::AuditEvent> rows;
  ASSERT_TRUE(Eventually([&] { return !(rows = Audit(q)).empty(); }));
  EXPECT_EQ(rows[0].detail(), "reason=DEADLINE_EXCEEDED");
  EXPECT_NE(Cars()["car-b"].state(), v1::CAR_WAITING);
  EXPECT_EQ(Vertices()[10].state(), v1::VERTEX_FREE);
  EXPECT_EQ(Vertices()[14].state(), v1::VERTEX_FREE);
}

TEST_F(FleetTest, ReleaseVertex_AnotherCarsVertexIsPermissionDenied) {
  auto a = Car("car-a", 1);
  auto b = Car("car-b", 2);
  EXPECT_RPC_ERROR(b->Release(1), PERMISSION_DENIED, "vertex 1 is held by car-a, not car-b");
  EXPECT_RPC_ERROR(b->Arrive(1), PERMISSION_DENIED, "held by car-a");
  EXPECT_RPC_ERROR(b->Release(2), FAILED_PRECONDITION, "the only vertex car-b holds");
  EXPECT_RPC_ERROR(b->Arrive(6), FAILED_PRECONDITION, "no reservation for vertex 6");
}

TEST_F(FleetTest, Sessions_AnOldEpochAfterAReconnectIsAborted) {
  auto first = Car("car-a", 1);
  const std::string old_session = first->session();
  const std::int64_t old_epoch = first->epoch();
  auto second = Car("car-a", 1);  // the car reconnects (resync)
  EXPECT_TRUE(second->welcome().resumed());
  EXPECT_EQ(second->epoch(), old_epoch + 1);
  EXPECT_TRUE(first->AwaitEnd()) << "the fenced stream must be ended by the server";
  EXPECT_RPC_ERROR(second->Release(1, old_session, old_epoch), ABORTED, "unknown session");
  EXPECT_RPC_ERROR(second->Release(1, second->session(), old_epoch), ABORTED, "stale epoch 1");
  v1::ReservePathRequest stale;
  stale.set_epoch(old_epoch);
  stale.set_target_vertex_id(14);
  v1::ReservePathReply r;
  EXPECT_RPC_ERROR(second->Reserve(stale, &r, 5s), ABORTED, "stale epoch");
  // The new session works, and the old stream's end did not quarantine it.
  EXPECT_TRUE(second->ReserveTarget(14, false, &r).ok());
  EXPECT_EQ(Cars()["car-a"].state(), v1::CAR_DRIVING);
}

TEST_F(FleetTest, Sessions_UnknownOrEmptySessionIsRefused) {
  auto a = Car("car-a", 1);
  EXPECT_RPC_ERROR(a->Release(1, "0123", 1), ABORTED, "unknown session '0123'");
  grpc::ClientContext ctx;
  v1::ReleaseVertexRequest r;
  v1::ReleaseVertexReply reply;
  EXPECT_RPC_ERROR(v1::Fleet::NewStub(channel_)->ReleaseVertex(&ctx, r, &reply), INVALID_ARGUMENT,
                   "session_id is empty");
}

TEST_F(FleetTest, LostCar_StreamCutQuarantinesEverythingItHoldsUntilItResyncs) {
  auto a = Car("car-a", 1);
  auto b = Car("car-b", 2);
  Reserve(*a, {1, 6, 10, 14});
  a->Cut();
  ASSERT_TRUE(Eventually([&] { return Cars()["car-a"].state() == v1::CAR_LOST; }));
  auto v = Vertices();
  for (int id : {1, 6, 10, 14}) EXPECT_EQ(v[id].state(), v1::VERTEX_QUARANTINED) << id;
  v1::ReservePathReply r;
  EXPECT_RPC_ERROR(b->ReservePath({2, 6, 5}, false, &r), FAILED_PRECONDITION,
                   "vertex 6 quarantined by car-a");
  // It comes back standing on 6: 1 behind it is released, 10 and 14 ahead kept.
  auto back = Car("car-a", 6);
  EXPECT_TRUE(back->welcome().resumed());
  EXPECT_EQ(std::vector<std::int32_t>(back->welcome().grant().ahead().begin(),
                                      back->welcome().grant().ahead().end()),
            (std::vector<std::int32_t>{10, 14}));
  v = Vertices();
  EXPECT_EQ(v[1].state(), v1::VERTEX_FREE);
  EXPECT_EQ(v[6].state(), v1::VERTEX_OCCUPIED);
  EXPECT_EQ(v[10].state(), v1::VERTEX_RESERVED);
  v1::QueryAuditRequest q;
  q.set_kind("quarantine");
  auto rows = Audit(q);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].detail(), "reason=stream closed");
}

TEST_F(FleetTest, DriveReports_AreAppliedAndRefusalsComeBackOnTheStream) {
  auto a = Car("car-a", 1);
  Reserve(*a, {1, 6, 5});
  ASSERT_TRUE(a->Arrived(6));
  ASSERT_TRUE(a->Departed(1));
  ASSERT_TRUE(Eventually([&] { return Vertices()[1].state() == v1::VERTEX_FREE; }));
  EXPECT_EQ(Vertices()[6].state(), v1::VERTEX_OCCUPIED);
  ASSERT_TRUE(a->Arrived(10));  // not reserved
  auto rejected = a->Await([](const v1::ServerCommand& c) { return c.has_rejected(); });
  ASSERT_TRUE(rejected);
  EXPECT_EQ(rejected->rejected().code(), 9);
  EXPECT_EQ(rejected->rejected().report(), "arrived");
  EXPECT_NE(rejected->rejected().message().find("no reservation for vertex 10"), std::string::npos);

  v1::CarReport obstruction;
  obstruction.mutable_exception()->set_level(v1::URGENT);
  obstruction.mutable_exception()->set_kind(v1::OBSTRUCTION);
  obstruction.mutable_exception()->set_vertex_id(6);
  obstruction.mutable_exception()->set_detail("ir_ffl=2.1");
  ASSERT_TRUE(a->Report(obstruction));
  ASSERT_TRUE(Eventually([&] { return Cars()["car-a"].state() == v1::CAR_OBSTRUCTED; }));
  v1::QueryAuditRequest q;
  q.set_kind("exception");
  auto rows = Audit(q);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].detail(), "state=start level=URGENT kind=OBSTRUCTION detail=ir_ffl=2.1");
  EXPECT_EQ(rows[0].vertex_id(), 6);

  v1::CarReport unlevelled;
  unlevelled.mutable_exception()->set_kind(v1::OBSTRUCTION);
  ASSERT_TRUE(a->Report(unlevelled));
  rejected = a->Await([](const v1::ServerCommand& c) { return c.has_rejected(); });
  ASSERT_TRUE(rejected);
  EXPECT_EQ(rejected->rejected().code(), 3);

  v1::CarReport battery;
  battery.mutable_battery()->set_battery(0.25);
  ASSERT_TRUE(a->Report(battery));
  ASSERT_TRUE(Eventually([&] { return Cars()["car-a"].battery() == 0.25; }));
}

TEST_F(FleetTest, ReportArrival_AtTheTargetCompletesTheGrant) {
  auto a = Car("car-a", 1);
  Reserve(*a, {1, 6, 5});
  v1::ReportArrivalReply reply;
  ASSERT_TRUE(a->Arrive(6, &reply).ok());
  EXPECT_FALSE(reply.grant_done());
  ASSERT_TRUE(a->Arrive(5, &reply).ok());
  EXPECT_TRUE(reply.grant_done());
  EXPECT_EQ(Cars()["car-a"].state(), v1::CAR_IDLE);
}

TEST_F(FleetTest, Limits_AnOversizedRequestIsResourceExhausted) {
  grpc::ClientContext ctx;
  v1::BlockVertexRequest r;
  r.set_vertex_id(14);
  r.set_reason(std::string(2 << 20, 'x'));
  v1::BlockVertexReply reply;
  EXPECT_EQ(admin_->BlockVertex(&ctx, r, &reply).error_code(),
            grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(Vertices()[14].state(), v1::VERTEX_FREE);
}

// A separate server whose lot gives cars half a second of silence.
class HeartbeatTest : public RpcTest {
 protected:
  void SetUp() override { StartServer(SeedLotWith("heartbeat_timeout_s = 0.5")); }
};

TEST_F(HeartbeatTest, LostCar_SilentPastTheHeartbeatTimeoutIsQuarantined) {
  // Taken before car-a's hello: the server cannot have heard from it earlier.
  const auto start = std::chrono::steady_clock::now();
  auto silent = Car("car-a", 1);
  auto chatty = Car("car-b", 2);
  // car-b reports as a car must (every heartbeat_interval_ms); car-a says nothing.
  while (!silent->AwaitEnd(std::chrono::milliseconds(chatty->welcome().heartbeat_interval_ms()))) {
    ASSERT_TRUE(chatty->Heartbeat());
    ASSERT_LT(std::chrono::steady_clock::now() - start, 20s) << "car-a was never marked lost";
  }
  EXPECT_GE(std::chrono::steady_clock::now() - start, 450ms);
  ASSERT_TRUE(Eventually([&] { return Vertices()[1].state() == v1::VERTEX_QUARANTINED; }));
  EXPECT_EQ(Cars()["car-a"].state(), v1::CAR_LOST);
  EXPECT_EQ(Cars()["car-b"].state(), v1::CAR_IDLE);
  v1::QueryAuditRequest q;
  q.set_kind("quarantine");
  auto rows = Audit(q);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].car_id(), "car-a");
  EXPECT_NE(rows[0].detail().find("no report for more than 500 ms"), std::string::npos);
}

}  // namespace
}  // namespace valet::testing
