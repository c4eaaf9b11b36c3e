// valet.v1.Admin against a real server: queries, dispatch, overrides, the
// lot's shutdown, the audit log and live events, each with its errors.
#include <atomic>
#include <future>
#include <thread>

#include "tests/server/rpc/rpc_fixture.h"

namespace valet::testing {
namespace {

class AdminTest : public RpcTest {
 protected:
  void SetUp() override { StartServer(); }

  template <typename Req, typename Rep, typename Call>
  grpc::Status Call3(Call call, const Req& req, Rep* rep) {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + 10s);
    return ((*admin_).*call)(&ctx, req, rep);
  }
  grpc::Status SendCar(const std::string& car, std::int32_t target, v1::SendCarReply* reply) {
    v1::SendCarRequest r;
    r.set_car_id(car);
    r.set_target_vertex_id(target);
    r.set_reason("test");
    return Call3(&v1::Admin::Stub::SendCar, r, reply);
  }
  // car-b stands on 14 and is granted its way out (14 -> 10 -> 9) but has
  // not moved yet; then car-a, on 1, is sent to 14 (figure-9 precedence).
  struct LeavingTarget {
    std::unique_ptr<CarClient> a, b;
    v1::ReservePathReply away;
    v1::SendCarReply reply;
  };
  LeavingTarget SendToALeavingTarget() {
    LeavingTarget t{Car("car-a", 1), Car("car-b", 14), {}, {}};
    EXPECT_TRUE(t.b->ReservePath({14, 10, 9}, false, &t.away).ok());
    EXPECT_TRUE(SendCar("car-a", 14, &t.reply).ok());
    return t;
  }
  grpc::Status Block(std::int32_t v, const std::string& reason) {
    v1::BlockVertexRequest r;
    r.set_vertex_id(v);
    r.set_reason(reason);
    v1::BlockVertexReply reply;
    return Call3(&v1::Admin::Stub::BlockVertex, r, &reply);
  }
  grpc::Status Unblock(std::int32_t v, const std::string& reason) {
    v1::UnblockVertexRequest r;
    r.set_vertex_id(v);
    r.set_reason(reason);
    v1::UnblockVertexReply reply;
    return Call3(&v1::Admin::Stub::UnblockVertex, r, &reply);
  }
  grpc::Status ForceRelease(std::int32_t v, const std::string& reason, v1::ForceReleaseReply* rep) {
    v1::ForceReleaseRequest r;
    r.set_vertex_id(v);
    r.set_reason(reason);
    return Call3(&v1::Admin::Stub::ForceRelease, r, rep);
  }
  v1::GetStatsReply Stats() {
    v1::GetStatsReply reply;
    EXPECT_TRUE(Call3(&v1::Admin::Stub::GetStats, v1::GetStatsRequest{}, &reply).ok());
    return reply;
  }
};

TEST_F(AdminTest, GetLot_DescribesTheLotAndItsPolicy) {
  v1::GetLotReply lot;
  ASSERT_TRUE(Call3(&v1::Admin::Stub::GetLot, v1::GetLotRequest{}, &lot).ok());
  EXPECT_EQ(lot.name(), "seed-16");
  EXPECT_EQ(lot.vertex_count(), 16);
  EXPECT_EQ(lot.edge_count(), 16);
  EXPECT_EQ(std::vector<std::int32_t>(lot.charging().begin(), lot.charging().end()),
            (std::vector<std::int32_t>{13, 16}));
  EXPECT_EQ(lot.dropoff_size(), 1);
  EXPECT_EQ(lot.parking_size(), 8);
  EXPECT_DOUBLE_EQ(lot.policy().vertex_radius(), 4.0);
}

TEST_F(AdminTest, ListVertices_ShowsRoleStateHolderAndFiltersByRole) {
  auto a = Car("car-a", 1);
  auto v = Vertices();
  ASSERT_EQ(v.size(), 16u);
  EXPECT_EQ(v[1].role(), v1::ROLE_DROPOFF);
  EXPECT_EQ(v[6].role(), v1::ROLE_NONE);
  EXPECT_EQ(v[1].state(), v1::VERTEX_OCCUPIED);
  EXPECT_EQ(v[2].state(), v1::VERTEX_FREE);
  EXPECT_EQ(v[6].neighbours_size(), 5);  // 1 2 5 7 10
  v1::ListVerticesRequest only;
  only.set_role(v1::ROLE_CHARGING);
  v1::ListVerticesReply reply;
  ASSERT_TRUE(Call3(&v1::Admin::Stub::ListVertices, only, &reply).ok());
  ASSERT_EQ(reply.vertices_size(), 2);
  EXPECT_EQ(reply.vertices(0).vertex_id(), 13);
  only.set_role(static_cast<v1::Role>(42));
  EXPECT_RPC_ERROR(Call3(&v1::Admin::Stub::ListVertices, only, &reply), INVALID_ARGUMENT,
                   "unknown role 42");
}

TEST_F(AdminTest, ListCarsAndListGrants_ShowTheGrantWithThePartStillAhead) {
  auto a = Car("car-a", 1);
  v1::ReservePathReply r;
  ASSERT_TRUE(a->ReservePath({1, 6, 10, 14}, false, &r).ok());
  ASSERT_TRUE(a->Arrive(6).ok());
  auto cars = Cars();
  const v1::CarInfo& info = cars["car-a"];
  EXPECT_EQ(info.state(), v1::CAR_DRIVING);
  EXPECT_EQ(info.vertex_id(), 6);
  EXPECT_EQ(info.session_id(), a->session());
  EXPECT_DOUBLE_EQ(info.battery(), 0.8);
  EXPECT_EQ(std::vector<std::int32_t>(info.grant().ahead().begin(), info.grant().ahead().end()),
            (std::vector<std::int32_t>{10, 14}));
  EXPECT_EQ(std::vector<std::int32_t>(info.holds().begin(), info.holds().end()),
            (std::vector<std::int32_t>{1, 6, 10, 14}));
  v1::ListGrantsReply grants;
  ASSERT_TRUE(Call3(&v1::Admin::Stub::ListGrants, v1::ListGrantsRequest{}, &grants).ok());
  ASSERT_EQ(grants.grants_size(), 1);
  EXPECT_EQ(grants.grants(0).grant_id(), r.grant().grant_id());
  EXPECT_EQ(grants.grants(0).ahead_size(), 2);
}

TEST_F(AdminTest, ListCars_ShowsTheLastReportedPoseOfTheSession) {
  auto a = Car("car-a", 1);
  EXPECT_FALSE(Cars()["car-a"].has_pose()) << "no pose reported yet";
  v1::ReservePathReply r;
  ASSERT_TRUE(a->ReservePath({1, 6, 10, 14}, false, &r).ok());
  for (const double x : {21.0, 22.5}) {
    v1::CarReport pose;
    pose.mutable_pose()->set_x(x);
    pose.mutable_pose()->set_y(30.25);
    pose.mutable_pose()->set_heading_rad(1.5);
    pose.mutable_pose()->set_next_vertex_id(6);
    ASSERT_TRUE(a->Report(pose));
  }
  // The server applies a stream's reports in order but after Report
  // returns: poll until the second one shows.
  v1::CarInfo info;
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  do {
    info = Cars()["car-a"];
  } while ((!info.has_pose() || info.pose().x() != 22.5) &&
           std::chrono::steady_clock::now() < deadline);
  ASSERT_TRUE(info.has_pose());
  EXPECT_DOUBLE_EQ(info.pose().x(), 22.5);
  EXPECT_DOUBLE_EQ(info.pose().y(), 30.25);
  EXPECT_DOUBLE_EQ(info.pose().heading_rad(), 1.5);
  EXPECT_EQ(info.pose().next_vertex_id(), 6);
  EXPECT_GT(info.pose().at_ms(), 0);
  EXPECT_LE(info.pose().at_ms(), info.last_report_ms());
  EXPECT_EQ(info.vertex_id(), 1) << "a pose never moves the car's vertex";
}

TEST_F(AdminTest, SendCar_ReservesAndPushesNavigateToTheCar) {
  auto a = Car("car-a", 1);
  v1::SendCarReply reply;
  ASSERT_TRUE(SendCar("car-a", 14, &reply).ok());
  EXPECT_FALSE(reply.waiting());
  auto nav = a->Await([](const v1::ServerCommand& c) { return c.has_navigate(); });
  ASSERT_TRUE(nav);
  EXPECT_EQ(nav->navigate().grant().grant_id(), reply.grant().grant_id());
  EXPECT_EQ(nav->navigate().grant().path_size(), 4);
  EXPECT_NE(nav->navigate().reason().find("operator SendCar to 14"), std::string::npos);
}

// The lot's other rule set: whole-path grants (rules.h R2, pipelining = false).
class WholePathAdminTest : public AdminTest {
 protected:
  void SetUp() override { StartServer(LotWithPipelining("seed-16", false)); }
};

TEST_F(AdminTest, SendCar_ToATargetItsCarIsLeavingIsGrantedBehindItAndClearedAsItLeaves) {
  // car-a follows car-b (rules.h F1) on 10 and onto 14, each handed over as
  // car-b leaves it.
  auto [a, b, away, reply] = SendToALeavingTarget();
  ASSERT_FALSE(HasFailure());
  ASSERT_FALSE(reply.waiting());
  std::vector<std::pair<int, std::string>> claims;
  for (const v1::Claim& c : reply.grant().claims()) claims.emplace_back(c.vertex_id(), c.after());
  EXPECT_EQ(claims, (std::vector<std::pair<int, std::string>>{{10, "car-b"}, {14, "car-b"}}));
  auto nav = a->Await([](const v1::ServerCommand& c) { return c.has_navigate(); });
  ASSERT_TRUE(nav) << "car-a never got navigate";
  EXPECT_FALSE(a->Await([](const v1::ServerCommand& c) { return c.has_cleared(); }, 0ms))
      << "cleared before car-b moved";
  ASSERT_TRUE(b->Drive(away.grant()).ok());
  EXPECT_FALSE(a->AwaitCleared(nav->navigate().grant(), 10)) << "10 never handed to car-a";
  EXPECT_FALSE(a->AwaitCleared(nav->navigate().grant(), 14)) << "14 never handed to car-a";
  ASSERT_TRUE(a->Drive(nav->navigate().grant()).ok());
}

TEST_F(WholePathAdminTest, SendCar_ToAnOccupiedTargetWaitsAndNavigatesOnceItIsFree) {
  // car-b's spot may be asked for, and car-a waits for it to leave.
  auto [a, b, away, reply] = SendToALeavingTarget();
  ASSERT_FALSE(HasFailure());
  EXPECT_TRUE(reply.waiting());
  ASSERT_GE(reply.waiting_for_size(), 1);
  EXPECT_EQ(reply.waiting_for(0).holder(), "car-b");
  const auto cars = Cars();
  EXPECT_EQ(cars.at("car-a").waiting_target(), 14);
  EXPECT_EQ(cars.at("car-a").waiting_for(), "vertex 10 reserved by car-b; vertex 14 occupied by car-b");
  ASSERT_TRUE(b->Drive(away.grant()).ok());
  auto nav = a->Await([](const v1::ServerCommand& c) { return c.has_navigate(); });
  ASSERT_TRUE(nav) << "car-a never got navigate";
  EXPECT_EQ(nav->navigate().grant().path(3), 14);
}

TEST_F(AdminTest, SendCar_ToABookedOrParkedTargetIsRefusedNamingTheCar) {
  auto a = Car("car-a", 1);
  auto b = Car("car-b", 14);
  auto c = Car("car-c", 10);
  v1::SendCarReply reply;
  EXPECT_RPC_ERROR(SendCar("car-a", 14, &reply), FAILED_PRECONDITION,
                   "car-b is parked on 14 with no grant or request taking it away; send it "
                   "elsewhere first");
  // car-a's request for 13 waits for car-c, standing on 10; car-b may not
  // book 13 as well.
  ASSERT_TRUE(SendCar("car-a", 13, &reply).ok());
  ASSERT_TRUE(reply.waiting());
  v1::QueryAuditRequest q;
  q.set_kind("request");
  const std::size_t requests = Audit(q).size();
  EXPECT_RPC_ERROR(SendCar("car-b", 13, &reply), FAILED_PRECONDITION,
                   "target 13 is booked by car-a (waiting request");
  EXPECT_EQ(Audit(q).size(), requests);  // a refusal writes nothing
}

TEST_F(AdminTest, SendCar_ErrorsSayWhatIsWrong) {
  auto a = Car("car-a", 1);
  v1::SendCarReply r;
  EXPECT_RPC_ERROR(SendCar("car-z", 14, &r), NOT_FOUND, "unknown car 'car-z'");
  EXPECT_RPC_ERROR(SendCar("", 14, &r), INVALID_ARGUMENT, "car_id is empty");
  EXPECT_RPC_ERROR(SendCar("car-a", 99, &r), INVALID_ARGUMENT, "unknown target vertex 99");
  EXPECT_RPC_ERROR(SendCar("car-a", 6, &r), INVALID_ARGUMENT, "intersection");
  a->Cut();
  ASSERT_TRUE(Eventually([&] { return Cars()["car-a"].state() == v1::CAR_LOST; }));
  EXPECT_RPC_ERROR(SendCar("car-a", 14, &r), FAILED_PRECONDITION, "car-a is not connected");
}

TEST_F(AdminTest, DropOffAndRequestPickup_RefuseWhatTheyCannotDo) {
  auto a = Car("car-a", 2);
  v1::DropOffReply d;
  EXPECT_RPC_ERROR(Call3(&v1::Admin::Stub::DropOff, v1::DropOffRequest{}, &d), INVALID_ARGUMENT,
                   "car_id is empty");
  v1::DropOffRequest drop;
  drop.set_car_id("ghost");
  EXPECT_RPC_ERROR(Call3(&v1::Admin::Stub::DropOff, drop, &d), NOT_FOUND, "unknown car 'ghost'");
  drop.set_car_id("car-a");
  EXPECT_RPC_ERROR(Call3(&v1::Admin::Stub::DropOff, drop, &d), FAILED_PRECONDITION,
                   "car-a stands on vertex 2 (parking), not on a drop-off vertex");
  v1::RequestPickupRequest pick;
  pick.set_car_id("ghost");
  v1::RequestPickupReply p;
  EXPECT_RPC_ERROR(Call3(&v1::Admin::Stub::RequestPickup, pick, &p), NOT_FOUND,
                   "unknown car 'ghost'");
}

TEST_F(AdminTest, PauseAndResume_ReachTheCarAndAreAudited) {
  auto a = Car("car-a", 1);
  auto b = Car("car-b", 2);
  v1::PauseRequest pause;
  pause.set_reason("person on the lane");
  v1::PauseReply paused;
  ASSERT_TRUE(Call3(&v1::Admin::Stub::Pause, pause, &paused).ok());
  EXPECT_EQ(paused.cars_size(), 2);
  ASSERT_TRUE(a->Await([](const v1::ServerCommand& c) { return c.has_pause(); }));
  ASSERT_TRUE(b->Await([](const v1::ServerCommand& c) { return c.has_pause(); }));
  EXPECT_EQ(Cars()["car-a"].state(), v1::CAR_PAUSED);
  v1::ResumeRequest resume;
  resume.set_car_id("car-a");
  resume.set_reason("lane clear");
  v1::ResumeReply resumed;
  ASSERT_TRUE(Call3(&v1::Admin::Stub::Resume, resume, &resumed).ok());
  ASSERT_TRUE(a->Await([](const v1::ServerCommand& c) { return c.has_resume(); }));
  EXPECT_EQ(Cars()["car-a"].state(), v1::CAR_IDLE);
  EXPECT_EQ(Cars()["car-b"].state(), v1::CAR_PAUSED);
  v1::QueryAuditRequest q;
  q.set_kind("pause");
  auto rows = Audit(q);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].detail(), "reason=person on the lane cars=2");

  pause.clear_reason();
  EXPECT_RPC_ERROR(Call3(&v1::Admin::Stub::Pause, pause, &paused), INVALID_ARGUMENT,
                   "reason is required");
  pause.set_reason("x");
  pause.set_car_id("car-z");
  EXPECT_RPC_ERROR(Call3(&v1::Admin::Stub::Pause, pause, &paused), NOT_FOUND, "unknown car");
}

TEST_F(AdminTest, BlockUnblockForceRelease_OverrideTheLedgerWithAReason) {
  auto a = Car("car-a", 1);
  ASSERT_TRUE(Block(14, "oil spill").ok());
  EXPECT_EQ(Vertices()[14].state(), v1::VERTEX_BLOCKED);
  v1::ReservePathReply r;
  // A blocked target is refused at the door (rules.h R3), before any conflict.
  EXPECT_RPC_ERROR(a->ReservePath({1, 6, 10, 14}, false, &r), FAILED_PRECONDITION,
                   "target 14 is blocked by an operator; unblock it first");
  EXPECT_RPC_ERROR(Block(14, "again"), FAILED_PRECONDITION, "already blocked");
  EXPECT_RPC_ERROR(Block(1, "x"), FAILED_PRECONDITION, "occupied by car-a");
  EXPECT_RPC_ERROR(Block(99, "x"), INVALID_ARGUMENT, "unknown vertex 99");
  EXPECT_RPC_ERROR(Block(15, ""), INVALID_ARGUMENT, "reason is required");
  ASSERT_TRUE(Unblock(14, "cleaned").ok());
  EXPECT_EQ(Vertices()[14].state(), v1::VERTEX_FREE);
  EXPECT_RPC_ERROR(Unblock(14, "again"), FAILED_PRECONDITION, "not blocked");

  a->Cut();
  ASSERT_TRUE(Eventually([&] { return Vertices()[1].state() == v1::VERTEX_QUARANTINED; }));
  v1::ForceReleaseReply fr;
  ASSERT_TRUE(ForceRelease(1, "car-a towed away", &fr).ok());
  EXPECT_EQ(fr.was_holder(), "car-a");
  EXPECT_EQ(Vertices()[1].state(), v1::VERTEX_FREE);
  EXPECT_RPC_ERROR(ForceRelease(1, "again", &fr), FAILED_PRECONDITION, "already free");
  EXPECT_RPC_ERROR(ForceRelease(2, "", &fr), INVALID_ARGUMENT, "reason is required");
  v1::QueryAuditRequest q;
  q.set_kind("force_release");
  auto rows = Audit(q);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].detail(), "was=quarantined reason=car-a towed away");
}

TEST_F(AdminTest, Shutdown_StopsNewGrantsStopsCarsInMotionThenTellsEveryCarAndExits) {
  auto a = Car("car-a", 1);
  auto b = Car("car-b", 2);
  auto c = Car("car-c", 10);
  v1::ReservePathReply r;
  ASSERT_TRUE(a->ReservePath({1, 6, 5}, false, &r).ok());
  auto waiting = std::async(std::launch::async, [&] {
    v1::ReservePathReply w;
    return b->ReserveTarget(13, true, &w, 30s);  // waits for car-c standing on 10
  });
  ASSERT_TRUE(Eventually([&] { return Cars()["car-b"].state() == v1::CAR_WAITING; }));
  v1::ShutdownRequest req;
  v1::ShutdownReply reply;
  EXPECT_RPC_ERROR(Call3(&v1::Admin::Stub::Shutdown, req, &reply), INVALID_ARGUMENT,
                   "reason is required");
  req.set_reason("fire drill");
  ASSERT_TRUE(Call3(&v1::Admin::Stub::Shutdown, req, &reply).ok());
  EXPECT_EQ(reply.cars_told(), 3);
  ASSERT_EQ(reply.stopping_size(), 1);
  EXPECT_EQ(reply.stopping(0), "car-a");
  EXPECT_GT(reply.deadline_ms(), 0);
  EXPECT_RPC_ERROR(waiting.get(), FAILED_PRECONDITION, "the lot is shut down (fire drill)");
  ASSERT_TRUE(a->Await([](const v1::ServerCommand& x) { return x.has_stop_at_next_vertex(); }));
  EXPECT_FALSE(c->Await([](const v1::ServerCommand& x) { return x.has_stop_at_next_vertex(); },
                        0ms));
  EXPECT_RPC_ERROR(c->ReserveTarget(15, false, &r), FAILED_PRECONDITION, "the lot is shut down");
  EXPECT_RPC_ERROR(Call3(&v1::Admin::Stub::Shutdown, req, &reply), FAILED_PRECONDITION,
                   "already shut down");
  // The car in motion stops at its next vertex: the rest of its grant is
  // released. Until it stands there, nobody is told to shut down.
  v1::CarReport stop;
  stop.mutable_stopping_at()->set_vertex_id(6);
  ASSERT_TRUE(a->Report(stop));
  ASSERT_TRUE(Eventually([&] { return Vertices()[5].state() == v1::VERTEX_FREE; }));
  EXPECT_EQ(Vertices()[6].holder(), "car-a");
  EXPECT_EQ(Vertices()[1].holder(), "car-a");  // holds are kept
  EXPECT_FALSE(c->Await([](const v1::ServerCommand& x) { return x.has_shutdown(); }, 0ms));
  ASSERT_TRUE(a->Arrived(6));
  for (CarClient* car : {a.get(), b.get(), c.get()}) {
    EXPECT_TRUE(car->Await([](const v1::ServerCommand& x) { return x.has_shutdown(); }))
        << car->car_id();
  }
  AwaitServerExit();
  const auto begin = AuditInDb("shutdown_begin");
  ASSERT_EQ(begin.size(), 1u);
  // The ledger was closed to new grants before any waiter was withdrawn, so
  // no waiter can be granted a path nobody will drive while the lot stops.
  const auto closed = AuditInDb("close_grants");
  ASSERT_EQ(closed.size(), 1u);
  for (const AuditRecord& w : AuditInDb("withdraw")) EXPECT_LT(closed[0].seq, w.seq);
  for (const AuditRecord& g : AuditInDb("grant")) EXPECT_LT(g.seq, closed[0].seq);
  // Withdrawn once: by the shutdown, or by the waiting call it woke.
  EXPECT_EQ(AuditInDb("withdraw").size(), 1u);
  const auto done = AuditInDb("shutdown_done");
  ASSERT_EQ(done.size(), 1u);
  EXPECT_NE(done[0].detail.find("at_rest=car-a@6,car-b@2,car-c@10"), std::string::npos)
      << done[0].detail;
  EXPECT_NE(done[0].detail.find("not_at_rest=-"), std::string::npos) << done[0].detail;
}

TEST_F(AdminTest, QueryAudit_FiltersAndRefusesBadRanges) {
  auto a = Car("car-a", 1);
  auto b = Car("car-b", 2);
  v1::ReservePathReply r;
  ASSERT_TRUE(a->ReservePath({1, 6, 10, 14}, false, &r).ok());
  const auto all = Audit();
  ASSERT_EQ(all.size(), 4u);  // enter, enter, request, grant
  for (std::size_t i = 1; i < all.size(); ++i) {
    EXPECT_EQ(all[i].seq(), all[i - 1].seq() + 1);
    EXPECT_EQ(all[i].prev_hash(), all[i - 1].hash());
  }
  v1::QueryAuditRequest q;
  q.set_car_id("car-b");
  EXPECT_EQ(Audit(q).size(), 1u);
  q.Clear();
  q.set_kind("grant");
  auto grants = Audit(q);
  ASSERT_EQ(grants.size(), 1u);
  EXPECT_EQ(grants[0].detail(), "claims=none");
  EXPECT_EQ(std::vector<int>(grants[0].path().begin(), grants[0].path().end()),
            (std::vector<int>{1, 6, 10, 14}));
  EXPECT_EQ(grants[0].grant_id(), r.grant().grant_id());
  q.Clear();
  q.set_vertex_id(2);
  EXPECT_EQ(Audit(q).size(), 1u);
  q.Clear();
  q.set_after_seq(all[1].seq());
  EXPECT_EQ(Audit(q).size(), 2u);
  q.Clear();
  q.set_limit(3);
  EXPECT_EQ(Audit(q).size(), 3u);
  q.Clear();
  q.set_since_ms(all[0].at_ms());
  q.set_until_ms(all.back().at_ms() + 1);
  EXPECT_EQ(Audit(q).size(), 4u);

  auto bad = [&](const v1::QueryAuditRequest& req) {
    grpc::ClientContext ctx;
    auto reader = admin_->QueryAudit(&ctx, req);
    v1::AuditEvent e;
    while (reader->Read(&e)) {
    }
    return reader->Finish();
  };
  q.Clear();
  q.set_limit(-1);
  EXPECT_RPC_ERROR(bad(q), INVALID_ARGUMENT, "limit must be 0");
  q.Clear();
  q.set_since_ms(10);
  q.set_until_ms(10);
  EXPECT_RPC_ERROR(bad(q), INVALID_ARGUMENT, "since_ms must be before until_ms");
}

TEST_F(AdminTest, WatchEvents_StreamsLiveAuditRowsFilteredByCar) {
  grpc::ClientContext ctx;
  v1::WatchEventsRequest req;
  req.set_car_id("car-a");
  auto watch = admin_->WatchEvents(&ctx, req);
  watch->WaitForInitialMetadata();  // subscribed: nothing from now on is missed
  auto b = Car("car-b", 2);
  auto a = Car("car-a", 1);
  // The audit row (from the ledger's writer) and the car event (from the
  // Drive handler) come from different threads: their order is not fixed.
  std::set<std::string> seen;
  v1::Event e;
  for (int i = 0; i < 2; ++i) {
    ASSERT_TRUE(watch->Read(&e));
    if (e.has_audit()) {
      EXPECT_EQ(e.audit().car_id(), "car-a") << "car-b's rows must be filtered out";
      seen.insert("audit:" + e.audit().kind());
    } else if (e.has_car()) {
      EXPECT_EQ(e.car().car_id(), "car-a");
      seen.insert("car:" + e.car().what());
    }
  }
  EXPECT_EQ(seen, (std::set<std::string>{"audit:enter", "car:connected"}));
  ctx.TryCancel();
  while (watch->Read(&e)) {
  }
  watch->Finish();
}

TEST_F(AdminTest, Deadlock_IsPublishedOnWatchEventsAndAudited) {
  grpc::ClientContext ctx;
  auto watch = admin_->WatchEvents(&ctx, v1::WatchEventsRequest{});
  watch->WaitForInitialMetadata();
  // Two cars standing on intersections; each waits for the vertex the other
  // stands on (targets a parked car stands on are refused: rules.h R3).
  auto a = Car("car-a", 6);
  auto b = Car("car-b", 10);
  auto wa = std::async(std::launch::async, [&] {
    v1::ReservePathReply r;
    return a->ReservePath({6, 10, 14}, true, &r, 5s);
  });
  ASSERT_TRUE(Eventually([&] { return Cars()["car-a"].state() == v1::CAR_WAITING; }));
  auto wb = std::async(std::launch::async, [&] {
    v1::ReservePathReply r;
    return b->ReservePath({10, 6, 2}, true, &r, 5s);
  });
  v1::Event e;
  bool found = false;
  while (!found && watch->Read(&e)) found = e.has_deadlock();
  ASSERT_TRUE(found);
  EXPECT_EQ(std::vector<std::string>(e.deadlock().cars().begin(), e.deadlock().cars().end()),
            (std::vector<std::string>{"car-a", "car-b"}));
  EXPECT_EQ(Stats().deadlocks(), 1);
  v1::QueryAuditRequest q;
  q.set_kind("deadlock");
  auto rows = Audit(q);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].detail(), "cycle=car-a -> car-b -> car-a");
  EXPECT_EQ(wa.get().error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  EXPECT_EQ(wb.get().error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  ctx.TryCancel();
  while (watch->Read(&e)) {
  }
  watch->Finish();
}

TEST_F(AdminTest, GetStats_CountsCarsHoldsGrantsAndCommits) {
  auto a = Car("car-a", 1);
  auto b = Car("car-b", 2);
  v1::ReservePathReply r;
  ASSERT_TRUE(a->ReservePath({1, 6, 10, 14}, false, &r).ok());
  const v1::GetStatsReply s = Stats();
  EXPECT_EQ(s.cars(), 2);
  EXPECT_EQ(s.connected_cars(), 2);
  EXPECT_EQ(s.holds(), 5);
  EXPECT_EQ(s.active_grants(), 1);
  EXPECT_EQ(s.waiting_requests(), 0);
  EXPECT_EQ(s.last_audit_seq(), 4);
  EXPECT_GE(s.commits(), 3);
  EXPECT_GT(s.uptime_ms(), 0);
}

TEST_F(AdminTest, VerifyAudit_ChecksTheLiveLogAsOneCommitWhileTheLedgerWrites) {
  auto a = Car("car-a", 1);
  v1::ReservePathReply r;
  ASSERT_TRUE(a->ReservePath({1, 6, 10, 14}, false, &r).ok());
  // Block and unblock 9 over and over: each commit writes a holds row and an
  // audit row together, so a check reading the two apart would see them disagree.
  std::atomic<bool> stop{false};
  std::atomic<int> toggles{0};
  std::thread writer([&] {
    while (!stop.load()) {
      if (!Block(9, "race").ok() || !Unblock(9, "race").ok()) return;
      toggles += 2;
    }
  });
  std::int64_t last_rows = 0;
  for (int i = 0; i < 20; ++i) {
    v1::VerifyAuditReply v;
    ASSERT_TRUE(Call3(&v1::Admin::Stub::VerifyAudit, v1::VerifyAuditRequest{}, &v).ok());
    EXPECT_TRUE(v.ok()) << v.DebugString();
    EXPECT_TRUE(v.chain_ok()) << v.chain_break();
    EXPECT_EQ(v.violations_size(), 0) << v.DebugString();
    EXPECT_EQ(v.holds_mismatch_size(), 0) << v.DebugString();
    EXPECT_EQ(v.first_bad_seq(), 0);
    EXPECT_EQ(v.last_seq(), v.rows()) << "seq runs 1..rows";
    EXPECT_GE(v.rows(), last_rows);
    last_rows = v.rows();
  }
  stop = true;
  writer.join();
  EXPECT_GT(toggles.load(), 0) << "the checks ran while the ledger wrote";

  v1::VerifyAuditReply quiet;
  ASSERT_TRUE(Call3(&v1::Admin::Stub::VerifyAudit, v1::VerifyAuditRequest{}, &quiet).ok());
  EXPECT_TRUE(quiet.ok());
  EXPECT_EQ(quiet.last_seq(), Stats().last_audit_seq());
}

}  // namespace
}  // namespace valet::testing
