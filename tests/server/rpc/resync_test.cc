// Recovery after OFF_PATH against a real server (rules.h C4, C5; issue 20):
// the server resyncs an off-path car on its own where that is safe, an
// operator does it with Admin.ResyncCar otherwise, and each refusal names
// its cause and changes nothing. seed-16: a 4 x 4 grid 20 units apart,
// vertex 1 at (20, 20), 7 at (60, 40); edges 1-6 2-6 5-6 6-7 6-10 3-7 4-7
// 7-8 7-10 9-10 10-11 10-13 10-14 11-12 11-15 11-16; vertex radius 4.
#include <set>

#include "tests/server/rpc/rpc_fixture.h"

namespace valet::testing {
namespace {

class ResyncTest : public RpcTest {
 protected:
  void SetUp() override { StartServer(); }

  static v1::CarReport OffPath(double x, double y) {
    v1::CarReport r;
    v1::ExceptionReport* e = r.mutable_exception();
    e->set_level(v1::CRITICAL);
    e->set_kind(v1::OFF_PATH);
    e->mutable_pose()->set_x(x);
    e->mutable_pose()->set_y(y);
    e->set_detail("pushed");
    return r;
  }
  static v1::CarReport Pose(double x, double y) {
    v1::CarReport r;
    r.mutable_pose()->set_x(x);
    r.mutable_pose()->set_y(y);
    return r;
  }
  // Reports are applied in order, and what one causes is queued on the
  // stream before the next is read: a report the server rejects is a
  // marker that everything sent before it was handled.
  static bool Handled(CarClient& car) {
    v1::CarReport bad;
    bad.mutable_battery()->set_battery(2);
    if (!car.Report(bad)) return false;
    return car.Await([](const v1::ServerCommand& c) { return c.has_rejected(); }).has_value();
  }
  static std::optional<v1::ServerCommand> ResyncTold(CarClient& car,
                                                     std::chrono::milliseconds wait = 10s) {
    return car.Await([](const v1::ServerCommand& c) { return c.has_resync(); }, wait);
  }
  grpc::Status Resync(const std::string& car, std::int32_t vertex, const std::string& reason,
                      v1::ResyncCarReply* reply) {
    grpc::ClientContext ctx;
    v1::ResyncCarRequest r;
    r.set_car_id(car);
    r.set_vertex_id(vertex);
    r.set_reason(reason);
    return admin_->ResyncCar(&ctx, r, reply);
  }
  std::set<std::int32_t> HoldsOf(const std::string& car) {
    const v1::CarInfo info = Cars()[car];
    return {info.holds().begin(), info.holds().end()};
  }
  std::vector<v1::AuditEvent> AuditOf(const std::string& kind) {
    v1::QueryAuditRequest q;
    q.set_kind(kind);
    return Audit(q);
  }
  // car-0 granted 2 -> 6 -> 10 -> 14, on 6 and gone from 2.
  std::unique_ptr<CarClient> Driving() {
    auto car = Car("car-0", 2);
    v1::ReservePathReply granted;
    EXPECT_TRUE(car->ReservePath({2, 6, 10, 14}, false, &granted).ok());
    EXPECT_TRUE(car->Arrive(6).ok());
    EXPECT_TRUE(car->Release(2).ok());
    return car;
  }
};

TEST_F(ResyncTest, Automatic_OffPathOnAFreeVertexIsResyncedThere) {
  auto car = Driving();
  // Put down on 7: 7 and the ends of its lanes are taken (C1), then the
  // server resyncs it on 7 (C5): everything else goes.
  ASSERT_TRUE(car->Report(OffPath(60.5, 40)));
  const auto told = ResyncTold(*car);
  ASSERT_TRUE(told);
  EXPECT_EQ(told->resync().vertex_id(), 7);
  EXPECT_NE(told->resync().reason().find("server ResyncCar to 7"), std::string::npos)
      << told->resync().reason();
  ASSERT_TRUE(Handled(*car));
  EXPECT_EQ(HoldsOf("car-0"), (std::set<std::int32_t>{7}));
  const auto rows = AuditOf("resync");
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].vertex_id(), 7);
  EXPECT_EQ(rows[0].detail(),
            "epoch=1 by=server x=60.50 y=40.00 distance=0.50 released=3,4,6,8,10 in_doubt= "
            "reason=off_path pose within the vertex's radius");
  // A car that answers with OFF_PATH again refused it: the server does not
  // try again on its own (no ping-pong), the operator may.
  ASSERT_TRUE(car->Report(OffPath(60.5, 40)));
  ASSERT_TRUE(Handled(*car));
  EXPECT_FALSE(ResyncTold(*car, 0ms));
  EXPECT_EQ(AuditOf("resync").size(), 1u);
  v1::ResyncCarReply reply;
  ASSERT_TRUE(Resync("car-0", 7, "checked: it is on 7", &reply).ok());
  ASSERT_TRUE(ResyncTold(*car));
  // It takes it (clears its OFF_PATH) and drives again from 7.
  v1::CarReport cleared = OffPath(60.5, 40);
  cleared.mutable_exception()->set_cleared(true);
  ASSERT_TRUE(car->Report(cleared));
  ASSERT_TRUE(Handled(*car));
  v1::ReservePathReply again;
  ASSERT_TRUE(car->ReservePath({7, 8}, false, &again).ok());
  EXPECT_TRUE(again.has_grant());
}

TEST_F(ResyncTest, BetweenVertices_TheOperatorResyncsOnceItStandsOnOne) {
  auto car = Driving();
  ASSERT_TRUE(car->Report(OffPath(70, 30)));  // on the lane 4-7, within no radius
  ASSERT_TRUE(Handled(*car));
  EXPECT_FALSE(ResyncTold(*car, 0ms));
  EXPECT_TRUE(AuditOf("resync").empty());
  const std::set<std::int32_t> held = HoldsOf("car-0");
  EXPECT_EQ(held, (std::set<std::int32_t>{4, 6, 7, 10}));
  v1::ResyncCarReply reply;
  EXPECT_RPC_ERROR(Resync("car-0", 7, "seen on 7", &reply), FAILED_PRECONDITION,
                   "car-0's last reported pose (70.00, 30.00) is 14.14 from vertex 7, farther "
                   "than its radius 4.00");
  EXPECT_RPC_ERROR(Resync("car-0", 99, "x", &reply), NOT_FOUND, "unknown vertex 99");
  EXPECT_RPC_ERROR(Resync("ghost", 7, "x", &reply), NOT_FOUND, "unknown car 'ghost'");
  EXPECT_RPC_ERROR(Resync("car-0", 7, "", &reply), INVALID_ARGUMENT, "reason is required");
  EXPECT_RPC_ERROR(Resync("bad id", 7, "x", &reply), INVALID_ARGUMENT, "car_id");
  EXPECT_EQ(HoldsOf("car-0"), held);
  // Pushed on to 7, its next pose report says so.
  ASSERT_TRUE(car->Report(Pose(60, 41)));
  ASSERT_TRUE(Handled(*car));
  ASSERT_TRUE(Resync("car-0", 7, "pushed on to 7", &reply).ok());
  EXPECT_EQ(std::set<std::int32_t>(reply.released().begin(), reply.released().end()),
            (std::set<std::int32_t>{4, 6, 10}));
  EXPECT_DOUBLE_EQ(reply.distance(), 1.0);
  const auto told = ResyncTold(*car);
  ASSERT_TRUE(told);
  EXPECT_EQ(told->resync().vertex_id(), 7);
  EXPECT_EQ(HoldsOf("car-0"), (std::set<std::int32_t>{7}));
  const auto rows = AuditOf("resync");
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].detail(),
            "epoch=1 by=operator x=60.00 y=41.00 distance=1.00 released=4,6,10 in_doubt= "
            "reason=pushed on to 7");
}

TEST_F(ResyncTest, Contested_NoAutomaticResyncBothPausedTheOperatorDecides) {
  auto other = Car("car-1", 8);
  auto car = Driving();
  // On 7, whose lane end 8 is car-1's: both stop, nothing is resynced.
  ASSERT_TRUE(car->Report(OffPath(60, 40)));
  ASSERT_TRUE(Handled(*car));
  EXPECT_FALSE(ResyncTold(*car, 0ms));
  EXPECT_TRUE(other->Await([](const v1::ServerCommand& c) { return c.has_pause(); }));
  EXPECT_EQ(AuditOf("off_path_conflict").size(), 1u);
  // 7 itself is car-0's: the operator may resync it there; 8 stays car-1's.
  v1::ResyncCarReply reply;
  EXPECT_RPC_ERROR(Resync("car-0", 8, "x", &reply), FAILED_PRECONDITION,
                   "is 20.00 from vertex 8");
  ASSERT_TRUE(Resync("car-0", 7, "car-1 is on 8, car-0 on 7", &reply).ok());
  EXPECT_TRUE(ResyncTold(*car));
  EXPECT_EQ(HoldsOf("car-0"), (std::set<std::int32_t>{7}));
  EXPECT_EQ(HoldsOf("car-1"), (std::set<std::int32_t>{8}));
}

TEST_F(ResyncTest, InDoubt_OnlyTheOperatorResyncs) {
  // Robot 0 may still stand on 2 (rule P1): car-0 came back as robot 1 on 3.
  auto a = Car("car-0", 2);
  a->Cut();
  ASSERT_TRUE(Eventually([&] { return Cars()["car-0"].state() == v1::CAR_LOST; }));
  CarClient b(channel_, "car-0");
  ASSERT_TRUE(b.Open(3, 0.8, 1).ok());
  EXPECT_EQ(Vertices()[2].state(), v1::VERTEX_QUARANTINED);
  ASSERT_TRUE(b.Report(OffPath(60, 21)));  // on 3 after all, off the path it believed
  ASSERT_TRUE(Handled(b));
  EXPECT_FALSE(ResyncTold(b, 0ms));
  EXPECT_TRUE(AuditOf("resync").size() == 1u);  // the hello's only
  EXPECT_EQ(Vertices()[2].state(), v1::VERTEX_QUARANTINED);
  // The operator has checked spot 2: the resync confirms it, as ForceRelease would.
  v1::ResyncCarReply reply;
  ASSERT_TRUE(Resync("car-0", 3, "spot 2 checked empty", &reply).ok());
  EXPECT_TRUE(ResyncTold(b));
  EXPECT_EQ(HoldsOf("car-0"), (std::set<std::int32_t>{3}));
  EXPECT_EQ(Vertices()[2].state(), v1::VERTEX_FREE);
}

TEST_F(ResyncTest, RefusedForACarThatIsNotConnectedOrDrives) {
  auto car = Car("car-0", 2);
  v1::ReservePathReply granted;
  ASSERT_TRUE(car->ReservePath({2, 6, 5}, false, &granted).ok());
  ASSERT_TRUE(car->Report(Pose(40, 21)));
  ASSERT_TRUE(Handled(*car));
  v1::ResyncCarReply reply;
  EXPECT_RPC_ERROR(Resync("car-0", 2, "x", &reply), FAILED_PRECONDITION, "car-0 drives grant");
  car->Cut();
  ASSERT_TRUE(Eventually([&] { return Cars()["car-0"].state() == v1::CAR_LOST; }));
  EXPECT_RPC_ERROR(Resync("car-0", 2, "x", &reply), FAILED_PRECONDITION,
                   "car-0 is not connected");
  EXPECT_TRUE(AuditOf("resync").empty());
}

}  // namespace
}  // namespace valet::testing
