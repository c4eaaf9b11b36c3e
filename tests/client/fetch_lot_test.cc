// FetchLot against in-process gRPC servers: what a car makes of the map, and
// which failures it waits out (the server not up yet) and which it does not
// (a refusal every retry would hear again).
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <memory>

#include "client/session.h"
#include "valet/v1/admin.grpc.pb.h"
#include "valet/v1/fleet.grpc.pb.h"

namespace valet::testing {
namespace {

using namespace std::chrono_literals;

// Two vertices, one of them charging, and a policy with unusual numbers so a
// field dropped on the way shows.
class OneEdgeFleet final : public v1::Fleet::Service {
 public:
  grpc::Status GetMap(grpc::ServerContext*, const v1::GetMapRequest*,
                      v1::GetMapReply* reply) override {
    reply->set_lot_name("one-edge");
    v1::Policy* p = reply->mutable_policy();
    p->set_vertex_radius(2.5);
    p->set_battery_charged(0.85);
    p->set_obstruction_timeout_s(7);
    p->set_ir_obstruction_threshold(3.5);
    p->set_max_wheel_speed(12);
    v1::MapVertex* a = reply->add_vertices();
    a->set_vertex_id(1);
    a->set_role(v1::ROLE_PARKING);
    a->set_x(10);
    a->set_y(20);
    a->add_neighbours(2);
    v1::MapVertex* b = reply->add_vertices();
    b->set_vertex_id(2);
    b->set_role(v1::ROLE_CHARGING);
    b->set_x(30);
    b->set_y(20);
    b->add_neighbours(1);
    return grpc::Status::OK;
  }
};

// A loopback server offering `service`.
class Server {
 public:
  explicit Server(grpc::Service* service) {
    grpc::ServerBuilder builder;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port_);
    builder.RegisterService(service);
    server_ = builder.BuildAndStart();
  }
  ~Server() {
    if (server_) server_->Shutdown(std::chrono::system_clock::now() + 5s);
  }
  std::shared_ptr<grpc::Channel> Channel() const {
    return grpc::CreateChannel("127.0.0.1:" + std::to_string(port_),
                               grpc::InsecureChannelCredentials());
  }
  int port() const { return port_; }

 private:
  int port_ = 0;
  std::unique_ptr<grpc::Server> server_;
};

TEST(FetchLotTest, ReadsPositionsChargingAndPolicyFromFleetGetMap) {
  OneEdgeFleet fleet;
  Server server(&fleet);
  ASSERT_NE(server.port(), 0);
  auto lot = car::FetchLot(server.Channel(), 10s);
  ASSERT_TRUE(lot.ok()) << lot.status().message();
  ASSERT_EQ(lot->vertices.size(), 2u);
  EXPECT_EQ(lot->vertices.at(1).position, Eigen::Vector2d(10, 20));
  EXPECT_FALSE(lot->vertices.at(1).charging);
  EXPECT_TRUE(lot->vertices.at(2).charging);
  EXPECT_DOUBLE_EQ(lot->policy.vertex_radius, 2.5);
  EXPECT_DOUBLE_EQ(lot->policy.battery_charged, 0.85);
  EXPECT_DOUBLE_EQ(lot->policy.obstruction_timeout_s, 7);
  EXPECT_DOUBLE_EQ(lot->policy.ir_obstruction_threshold, 3.5);
  EXPECT_DOUBLE_EQ(lot->policy.max_wheel_speed, 12);
  EXPECT_EQ(lot->StandingOn(Eigen::Vector2d(31, 21)), std::optional<car::VertexId>(2));
}

// Some other gRPC server on the port (Admin alone stands for any service
// but Fleet): GetMap is UNIMPLEMENTED, and would be at every retry.
TEST(FetchLotTest, AServerWithoutFleetIsARefusalNotAWait) {
  v1::Admin::Service not_fleet;
  Server server(&not_fleet);
  ASSERT_NE(server.port(), 0);
  auto lot = car::FetchLot(server.Channel(), 10s);
  ASSERT_FALSE(lot.ok());
  EXPECT_EQ(lot.status().code(), Code::kFailedPrecondition) << lot.status().message();
  EXPECT_NE(lot.status().message().find("Fleet.GetMap: 12 "), std::string::npos)
      << lot.status().message();
}

TEST(FetchLotTest, NoServerYetIsUnavailableSoTheCarWaits) {
  int port = 0;
  {
    v1::Admin::Service any;
    Server gone(&any);  // a port that was just free, now closed again
    port = gone.port();
  }
  auto channel =
      grpc::CreateChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials());
  auto lot = car::FetchLot(channel, 2s);
  ASSERT_FALSE(lot.ok());
  EXPECT_EQ(lot.status().code(), Code::kUnavailable) << lot.status().message();
}

TEST(FetchLotTest, AMapWithoutVerticesIsRefused) {
  class EmptyFleet final : public v1::Fleet::Service {
    grpc::Status GetMap(grpc::ServerContext*, const v1::GetMapRequest*,
                        v1::GetMapReply*) override {
      return grpc::Status::OK;
    }
  } fleet;
  Server server(&fleet);
  auto lot = car::FetchLot(server.Channel(), 10s);
  ASSERT_FALSE(lot.ok());
  EXPECT_EQ(lot.status().code(), Code::kFailedPrecondition);
  EXPECT_NE(lot.status().message().find("no vertex"), std::string::npos);
}

}  // namespace
}  // namespace valet::testing
