// The report that opened issue 34, against a real valet-server: a pick-up
// queued because its vertex was blocked is served the moment an operator
// unblocks it — also when the server restarted in between. The manager's
// periodic check is off (--manager-check-ms 0), so only the unblock's row
// can have made the manager look again.
//
// seed-16: pick-up 4; parking 2 3 5 8 9 12 14 15. The car waits on 3, one
// lane vertex from the pick-up: no spot is nearer, so it is not staged, and
// nothing but the unblock can send it.
#include <signal.h>

#include "tests/server/rpc/rpc_fixture.h"

namespace valet::testing {
namespace {

bool IsNavigate(const v1::ServerCommand& c) { return c.has_navigate(); }
bool IsHandOver(const v1::ServerCommand& c) { return c.has_hand_over(); }

class PickupReactionTest : public RpcTest {
 protected:
  void Start() { StartServer(BundledLot("seed-16"), {"--manager-check-ms", "0"}); }

  std::unique_ptr<CarClient> Open(const std::string& id, std::int32_t vertex) {
    auto car = std::make_unique<CarClient>(channel_, id);
    grpc::Status s = car->Open(vertex, 0.95);
    EXPECT_TRUE(s.ok()) << id << ": " << s.error_message();
    car->StartHeartbeats();
    return car;
  }

  grpc::Status Block(bool block, std::int32_t v) {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + 10s);
    if (block) {
      v1::BlockVertexRequest r;
      r.set_vertex_id(v);
      r.set_reason("test: pick-up closed");
      v1::BlockVertexReply reply;
      return admin_->BlockVertex(&ctx, r, &reply);
    }
    v1::UnblockVertexRequest r;
    r.set_vertex_id(v);
    r.set_reason("test: pick-up open again");
    v1::UnblockVertexReply reply;
    return admin_->UnblockVertex(&ctx, r, &reply);
  }

  v1::RequestPickupReply Pickup(const std::string& car) {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + 10s);
    v1::RequestPickupRequest r;
    r.set_car_id(car);
    v1::RequestPickupReply reply;
    grpc::Status s = admin_->RequestPickup(&ctx, r, &reply);
    EXPECT_TRUE(s.ok()) << s.error_message();
    return reply;
  }

  // The car is sent to pick-up vertex 4, drives there and is handed over.
  void ExpectServed(CarClient& car) {
    auto nav = car.Await(IsNavigate);
    ASSERT_TRUE(nav.has_value()) << car.car_id() << " was not sent to pick-up after the unblock";
    const v1::Grant& grant = nav->navigate().grant();
    ASSERT_EQ(grant.path(grant.path_size() - 1), 4);
    ASSERT_TRUE(car.Drive(grant).ok());
    ASSERT_TRUE(car.Await(IsHandOver).has_value());
  }
};

TEST_F(PickupReactionTest, UnblockingThePickUpVertexServesTheQueuedUser) {
  Start();
  auto car = Open("p3", 3);
  ASSERT_TRUE(Block(true, 4).ok());
  const v1::RequestPickupReply reply = Pickup("p3");
  ASSERT_TRUE(reply.queued());
  ASSERT_TRUE(Block(false, 4).ok());
  ExpectServed(*car);
  v1::QueryAuditRequest q;
  q.set_kind("dispatch");
  const auto rows = Audit(q);
  ASSERT_EQ(rows.size(), 1u) << "one drive, to pick-up: nothing staged";
  EXPECT_NE(rows[0].detail().find("pick-up request " + std::to_string(reply.pickup_id())),
            std::string::npos)
      << rows[0].detail();
  EXPECT_EQ(rows[0].detail().find("periodic check"), std::string::npos);
}

TEST_F(PickupReactionTest, AfterARestartTheResumedQueueIsServedWhenThePickUpReopens) {
  Start();
  auto car = Open("p3", 3);
  ASSERT_TRUE(Block(true, 4).ok());
  const v1::RequestPickupReply reply = Pickup("p3");
  ASSERT_TRUE(reply.queued());
  const auto killed = server_->Stop(SIGKILL, 10s);
  ASSERT_TRUE(killed.has_value());
  server_.reset();
  car.reset();  // its stream died with the server

  Start();
  {
    v1::QueryAuditRequest q;
    q.set_kind("manager_resumed");
    const auto rows = Audit(q);
    ASSERT_EQ(rows.size(), 1u);
    EXPECT_EQ(rows[0].detail(), "missions=0 pickups=1 dropped=0");
  }
  car = Open("p3", 3);
  // The car is back; the block survived the restart, so the request waits.
  ASSERT_TRUE(Eventually([&] {
    auto listed = Cars();
    return listed.count("p3") && !listed["p3"].session_id().empty();
  }));
  ASSERT_TRUE(Block(false, 4).ok());
  ExpectServed(*car);
}

}  // namespace
}  // namespace valet::testing
