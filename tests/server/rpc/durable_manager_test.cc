// The parking manager's state survives a crash (issue 16): three pick-ups
// queued, the server SIGKILLed and restarted on the same database, and the
// users are served in the order they asked, with the same request ids.
//
// seed-16: pick-up 4; parking 2 3 5 8 9 12 14 15.
#include <signal.h>

#include "tests/server/rpc/rpc_fixture.h"

namespace valet::testing {
namespace {

bool IsNavigate(const v1::ServerCommand& c) { return c.has_navigate(); }
bool IsHandOver(const v1::ServerCommand& c) { return c.has_hand_over(); }

class DurableManagerTest : public RpcTest {
 protected:
  // The queue's order across a crash is under test, not the choice of car:
  // under the nearest policy p5 would first drive to a staging spot beside
  // the busy pick-up vertex (pickup_policy_test.cc covers that).
  DurableManagerTest() { manager_flags_.insert(manager_flags_.end(), {"--pickup-policy", "baseline"}); }

  std::unique_ptr<CarClient> Open(const std::string& id, std::int32_t vertex) {
    auto car = std::make_unique<CarClient>(channel_, id);
    grpc::Status s = car->Open(vertex, 0.8);
    EXPECT_TRUE(s.ok()) << id << ": " << s.error_message();
    car->StartHeartbeats();
    return car;
  }

  grpc::Status Pickup(const std::string& car, v1::RequestPickupReply* reply) {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + 10s);
    v1::RequestPickupRequest r;
    r.set_car_id(car);
    return admin_->RequestPickup(&ctx, r, reply);
  }

  // The car drives to pick-up, is handed over, and its user drives it off.
  void ServeAtPickup(CarClient& car) {
    auto nav = car.Await(IsNavigate);
    ASSERT_TRUE(nav.has_value()) << car.car_id() << " was not sent to pick-up";
    ASSERT_EQ(nav->navigate().grant().path(nav->navigate().grant().path_size() - 1), 4);
    ASSERT_TRUE(car.Drive(nav->navigate().grant()).ok());
    ASSERT_TRUE(car.Await(IsHandOver).has_value());
    ASSERT_TRUE(car.Departed(4));
  }
};

TEST_F(DurableManagerTest, ThreeQueuedPickUpsAreServedInOrderAfterSigkill) {
  StartServer();
  std::map<std::string, std::int32_t> spots = {{"p2", 2}, {"p3", 3}, {"p5", 5}};
  std::map<std::string, std::unique_ptr<CarClient>> cars;
  cars["car-x"] = Open("car-x", 4);  // stands on the pick-up vertex: every request queues
  for (const auto& [id, spot] : spots) cars[id] = Open(id, spot);
  std::vector<std::int64_t> ids;
  for (const char* car : {"p5", "p2", "p3"}) {
    v1::RequestPickupReply reply;
    ASSERT_TRUE(Pickup(car, &reply).ok());
    ASSERT_TRUE(reply.queued()) << car;
    ids.push_back(reply.pickup_id());
  }
  const auto killed = server_->Stop(SIGKILL, 10s);
  ASSERT_TRUE(killed.has_value());
  EXPECT_EQ(*killed, 128 + SIGKILL);
  server_.reset();
  cars.clear();  // their streams died with the server

  StartServer();
  {
    v1::QueryAuditRequest q;
    q.set_kind("manager_resumed");
    const auto rows = Audit(q);
    ASSERT_EQ(rows.size(), 1u);
    EXPECT_EQ(rows[0].detail(), "missions=0 pickups=3 dropped=0");
  }
  for (const auto& [id, spot] : spots) cars[id] = Open(id, spot);
  cars["car-x"] = Open("car-x", 4);
  {  // car-x drives off the pick-up vertex to parking spot 8: it frees
    grpc::ClientContext ctx;
    v1::SendCarRequest send;
    send.set_car_id("car-x");
    send.set_target_vertex_id(8);
    v1::SendCarReply reply;
    ASSERT_TRUE(admin_->SendCar(&ctx, send, &reply).ok());
    auto nav = cars["car-x"]->Await(IsNavigate);
    ASSERT_TRUE(nav.has_value());
    ASSERT_TRUE(cars["car-x"]->Drive(nav->navigate().grant()).ok());
  }
  ServeAtPickup(*cars["p5"]);
  ServeAtPickup(*cars["p2"]);
  ServeAtPickup(*cars["p3"]);

  v1::QueryAuditRequest q;
  q.set_kind("dispatch");
  std::vector<std::string> order;
  for (const auto& row : Audit(q)) {
    if (row.detail().find("mission=to_pickup") == std::string::npos) continue;
    order.push_back(row.car_id());
    EXPECT_NE(row.detail().find("pick-up request " + std::to_string(ids[order.size() - 1])),
              std::string::npos)
        << row.detail();
  }
  EXPECT_EQ(order, (std::vector<std::string>{"p5", "p2", "p3"}));
  ASSERT_TRUE(Eventually([&] { return Cars()["p3"].state() == v1::CAR_LEFT; }));
}

}  // namespace
}  // namespace valet::testing
