// The parking manager inside a real valet-server, run as the user story
// wants it (--dropoff auto), driven by test cars over Fleet.Drive: drop-off → parking or
// charging, charged → parking, pick-ups queued and served, hand-over and
// leaving, the obstruction timeout's ordered shutdown and the operator's,
// each ending with the server exiting 0.
//
// seed-16: drop-off 1 (20,20), pick-up 4 (80,20), chargers 13 (20,80) and
// 16 (80,80), parking 2 3 5 8 9 12 14 15; edges 1-6 2-6 5-6 6-7 6-10 3-7
// 4-7 7-8 7-10 9-10 10-11 10-13 10-14 11-12 11-15 11-16.
#include "tests/server/rpc/rpc_fixture.h"

namespace valet::testing {
namespace {

bool IsNavigate(const v1::ServerCommand& c) { return c.has_navigate(); }

class ManagerTest : public RpcTest {
 protected:
  ManagerTest() { manager_flags_ = {"--dropoff", "auto"}; }

  std::unique_ptr<CarClient> Car(const std::string& id, std::int32_t vertex, double battery) {
    auto car = std::make_unique<CarClient>(channel_, id);
    grpc::Status s = car->Open(vertex, battery);
    EXPECT_TRUE(s.ok()) << id << ": " << s.error_message();
    car->StartHeartbeats();
    return car;
  }

  // The next navigate command, driven to its end the way a car must.
  v1::Grant DriveNext(CarClient& car) {
    auto nav = car.Await(IsNavigate);
    EXPECT_TRUE(nav.has_value()) << car.car_id() << " got no navigate";
    if (!nav) return {};
    grpc::Status s = car.Drive(nav->navigate().grant());
    EXPECT_TRUE(s.ok()) << s.error_message();
    return nav->navigate().grant();
  }

  grpc::Status Pickup(const std::string& car, v1::RequestPickupReply* reply) {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + 10s);
    v1::RequestPickupRequest r;
    r.set_car_id(car);
    return admin_->RequestPickup(&ctx, r, reply);
  }

  std::size_t Count(const std::string& kind) {
    v1::QueryAuditRequest q;
    q.set_kind(kind);
    return Audit(q).size();
  }

  v1::CarReport Obstruction(std::int32_t vertex, bool cleared) {
    v1::CarReport r;
    r.mutable_exception()->set_cleared(cleared);
    r.mutable_exception()->set_level(v1::URGENT);
    r.mutable_exception()->set_kind(v1::OBSTRUCTION);
    r.mutable_exception()->set_vertex_id(vertex);
    return r;
  }
};

std::int32_t Target(const v1::Grant& g) { return g.path(g.path_size() - 1); }

TEST_F(ManagerTest, DropOff_ACarEnteringAtDropOffIsSentToTheNearestParkingSpot) {
  StartServer();
  auto a = Car("car-a", 1, 0.8);
  auto nav = a->Await(IsNavigate);
  ASSERT_TRUE(nav.has_value());
  EXPECT_EQ(Target(nav->navigate().grant()), 2);  // 2 and 5 are 20 away; the lower id
  EXPECT_NE(nav->navigate().reason().find("drop-off"), std::string::npos);
  ASSERT_TRUE(a->Drive(nav->navigate().grant()).ok());
  ASSERT_TRUE(Eventually([&] { return Count("mission_done") == 1; }));
  v1::QueryAuditRequest q;
  q.set_kind("dispatch");
  const auto rows = Audit(q);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].car_id(), "car-a");
  EXPECT_EQ(rows[0].vertex_id(), 2);
}

TEST_F(ManagerTest, Charging_ALowCarChargesThenParksOnceCharged) {
  StartServer();
  auto a = Car("car-a", 1, 0.1);
  const v1::Grant to_charger = DriveNext(*a);
  EXPECT_EQ(Target(to_charger), 13);
  ASSERT_TRUE(a->Await([](const v1::ServerCommand& c) { return c.has_charge(); }));
  EXPECT_EQ(Count("charge_start"), 1u);
  v1::CarReport battery;
  battery.mutable_battery()->set_battery(0.5);
  ASSERT_TRUE(a->Report(battery));
  battery.mutable_battery()->set_battery(0.92);
  ASSERT_TRUE(a->Report(battery));
  const v1::Grant to_parking = DriveNext(*a);
  EXPECT_EQ(Target(to_parking), 9);  // 9 and 14 are 20 from 13; the lower id
  EXPECT_EQ(Count("charged"), 1u);
}

TEST_F(ManagerTest, DropOff_ByTheOperatorSaysWhereTheCarGoes) {
  manager_flags_ = {"--dropoff", "operator"};
  StartServer();
  auto a = Car("car-a", 1, 0.1);
  grpc::ClientContext ctx;
  v1::DropOffRequest r;
  r.set_car_id("car-a");
  v1::DropOffReply reply;
  ASSERT_TRUE(admin_->DropOff(&ctx, r, &reply).ok());
  EXPECT_EQ(reply.decision(), "charging");
  EXPECT_EQ(reply.target_vertex_id(), 13);
  auto nav = a->Await(IsNavigate);
  ASSERT_TRUE(nav.has_value());
  EXPECT_EQ(Target(nav->navigate().grant()), 13);
}

TEST_F(ManagerTest, Pickup_IsQueuedWhileNoCarIsReadyAndServedWhenOneIs) {
  StartServer();
  auto a = Car("car-a", 2, 0.8);  // parked
  v1::RequestPickupReply first;
  ASSERT_TRUE(Pickup("", &first).ok());
  EXPECT_EQ(first.car_id(), "car-a");
  EXPECT_FALSE(first.queued());
  EXPECT_EQ(first.pickup_vertex_id(), 4);
  v1::RequestPickupReply second;
  ASSERT_TRUE(Pickup("", &second).ok());
  EXPECT_TRUE(second.queued());
  EXPECT_EQ(second.position(), 1);
  EXPECT_EQ(Count("pickup_queued"), 1u);

  const v1::Grant to_pickup = DriveNext(*a);
  EXPECT_EQ(Target(to_pickup), 4);
  ASSERT_TRUE(a->Await([](const v1::ServerCommand& c) { return c.has_hand_over(); }));
  // A second car parks meanwhile: ready, but pick-up 4 is still car-a's.
  auto b = Car("car-b", 3, 0.8);
  EXPECT_FALSE(b->Await(IsNavigate, 300ms));
  // The user drives car-a off the pick-up vertex: it leaves the lot, and
  // the queued request is served by car-b.
  ASSERT_TRUE(a->Departed(4));
  ASSERT_TRUE(Eventually([&] { return Cars()["car-a"].state() == v1::CAR_LEFT; }));
  EXPECT_NE(Vertices()[4].holder(), "car-a");  // free, or reserved for car-b already
  auto nav = b->Await(IsNavigate);
  ASSERT_TRUE(nav.has_value());
  EXPECT_EQ(Target(nav->navigate().grant()), 4);
  EXPECT_EQ(Count("handover"), 1u);
  EXPECT_EQ(Count("leave"), 1u);
}

TEST_F(ManagerTest, Pickup_TheStreamClosingAfterHandOverIsTheUserDrivingAway) {
  StartServer();
  auto a = Car("car-a", 3, 0.8);
  v1::RequestPickupReply reply;
  ASSERT_TRUE(Pickup("car-a", &reply).ok());
  DriveNext(*a);
  ASSERT_TRUE(a->Await([](const v1::ServerCommand& c) { return c.has_hand_over(); }));
  ASSERT_TRUE(a->Finish().ok());
  ASSERT_TRUE(Eventually([&] { return Cars()["car-a"].state() == v1::CAR_LEFT; }));
  EXPECT_EQ(Vertices()[4].state(), v1::VERTEX_FREE);  // not quarantined
}

TEST_F(ManagerTest, Obstruction_LongerThanTheTimeoutShutsTheLotDownInOrderAndTheServerExits) {
  StartServer(SeedLotWith("obstruction_timeout_s = 0.5"));
  auto parked = Car("car-p", 14, 0.8);
  auto blocked = Car("car-o", 15, 0.8);
  auto moving = Car("car-m", 1, 0.8);  // dropped off: sent to parking 2
  auto nav = moving->Await(IsNavigate);
  ASSERT_TRUE(nav.has_value());
  const v1::Grant grant = nav->navigate().grant();
  ASSERT_TRUE(blocked->Report(Obstruction(15, false)));
  // The timeout passes with car-m still on its way: it is told to stop at
  // its next vertex, and nobody is told to shut down before it stands.
  ASSERT_TRUE(moving->Await([](const v1::ServerCommand& c) { return c.has_stop_at_next_vertex(); }));
  EXPECT_FALSE(parked->Await([](const v1::ServerCommand& c) { return c.has_shutdown(); }, 0ms));
  v1::ReservePathReply refused;
  EXPECT_RPC_ERROR(parked->ReserveTarget(3, false, &refused), FAILED_PRECONDITION,
                   "the lot is shut down");
  const std::int32_t next = grant.path(1);
  v1::CarReport stop;
  stop.mutable_stopping_at()->set_vertex_id(next);
  ASSERT_TRUE(moving->Report(stop));
  ASSERT_TRUE(moving->Arrived(next));
  for (CarClient* car : {parked.get(), blocked.get(), moving.get()}) {
    EXPECT_TRUE(car->Await([](const v1::ServerCommand& c) { return c.has_shutdown(); }))
        << car->car_id();
  }
  AwaitServerExit();
  const auto begin = AuditInDb("shutdown_begin");
  ASSERT_EQ(begin.size(), 1u);
  EXPECT_NE(begin[0].detail.find("cause=obstruction"), std::string::npos) << begin[0].detail;
  EXPECT_NE(begin[0].detail.find("car-o obstructed at vertex 15"), std::string::npos);
  const auto done = AuditInDb("shutdown_done");
  ASSERT_EQ(done.size(), 1u);
  EXPECT_NE(done[0].detail.find("not_at_rest=-"), std::string::npos) << done[0].detail;
  EXPECT_TRUE(AuditInDb("quarantine").empty());  // cars told to shut down are not lost
}

TEST_F(ManagerTest, Obstruction_ThatClearsInTimeStopsNothing) {
  StartServer(SeedLotWith("obstruction_timeout_s = 0.5"));
  auto a = Car("car-a", 14, 0.8);
  ASSERT_TRUE(a->Report(Obstruction(14, false)));
  ASSERT_TRUE(a->Report(Obstruction(14, true)));
  // Well past the timeout, the lot still grants.
  ASSERT_TRUE(Eventually([&] { return Count("exception") == 2; }));
  EXPECT_FALSE(a->Await([](const v1::ServerCommand& c) { return c.has_shutdown(); }, 1500ms));
  v1::ReservePathReply r;
  EXPECT_TRUE(a->ReserveTarget(15, false, &r).ok());
  EXPECT_EQ(Count("shutdown_begin"), 0u);
}

TEST_F(ManagerTest, Shutdown_ByTheOperatorWhileACarWaitsAtAnObstacle) {
  StartServer();
  auto a = Car("car-a", 1, 0.8);  // dropped off: on its way to 2
  auto nav = a->Await(IsNavigate);
  ASSERT_TRUE(nav.has_value());
  ASSERT_TRUE(a->Report(Obstruction(nav->navigate().grant().path(1), false)));
  ASSERT_TRUE(Eventually([&] { return Cars()["car-a"].state() == v1::CAR_OBSTRUCTED; }));
  auto b = Car("car-b", 14, 0.8);
  grpc::ClientContext ctx;
  v1::ShutdownRequest req;
  req.set_reason("storm");
  v1::ShutdownReply reply;
  ASSERT_TRUE(admin_->Shutdown(&ctx, req, &reply).ok());
  ASSERT_EQ(reply.stopping_size(), 1);
  EXPECT_EQ(reply.stopping(0), "car-a");
  // car-a stands still at its obstacle: nothing is in motion, the lot stops.
  for (CarClient* car : {a.get(), b.get()}) {
    EXPECT_TRUE(car->Await([](const v1::ServerCommand& c) { return c.has_shutdown(); }))
        << car->car_id();
  }
  AwaitServerExit();
  const auto done = AuditInDb("shutdown_done");
  ASSERT_EQ(done.size(), 1u);
  EXPECT_NE(done[0].detail.find("halted=car-a@1"), std::string::npos) << done[0].detail;
}

}  // namespace
}  // namespace valet::testing
