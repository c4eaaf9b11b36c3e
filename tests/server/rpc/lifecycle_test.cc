// The server as a process: reflection and health as grpcurl sees them,
// restart on the same database, and SIGTERM with open streams.
#include <future>

#include "grpc/health/v1/health.grpc.pb.h"
#include "grpc/reflection/v1/reflection.grpc.pb.h"
#include "grpc/reflection/v1alpha/reflection.grpc.pb.h"
#include "tests/server/rpc/reflection_client.h"
#include "tests/server/rpc/rpc_fixture.h"

namespace valet::testing {
namespace {

namespace health = grpc::health::v1;

class LifecycleTest : public RpcTest {};

// The two reflection versions a client may ask (grpcurl asks v1 first).
struct ReflectionV1 {
  using Service = grpc::reflection::v1::ServerReflection;
  using Request = grpc::reflection::v1::ServerReflectionRequest;
  using Response = grpc::reflection::v1::ServerReflectionResponse;
};
struct ReflectionV1alpha {
  using Service = grpc::reflection::v1alpha::ServerReflection;
  using Request = grpc::reflection::v1alpha::ServerReflectionRequest;
  using Response = grpc::reflection::v1alpha::ServerReflectionResponse;
};

template <class Api>
class ReflectionTest : public RpcTest {};
using ReflectionVersions = ::testing::Types<ReflectionV1, ReflectionV1alpha>;
TYPED_TEST_SUITE(ReflectionTest, ReflectionVersions);

TYPED_TEST(ReflectionTest, ListsFleetAdminHealthAndBothReflections) {
  this->StartServer();
  ReflectionClient<TypeParam> reflection(this->channel_);
  auto listed = reflection.ListServices();
  ASSERT_TRUE(listed.ok()) << listed.status().ToString();
  const std::set<std::string> names(listed->begin(), listed->end());
  EXPECT_EQ(names, (std::set<std::string>{"valet.v1.Admin", "valet.v1.Fleet",
                                          "grpc.health.v1.Health",
                                          "grpc.reflection.v1.ServerReflection",
                                          "grpc.reflection.v1alpha.ServerReflection"}));
}

// What grpcurl needs to call anything listed: the service's file with its
// imports, and from it every method's request and response type. The
// health service failed this before its descriptors were linked in.
TYPED_TEST(ReflectionTest, EveryListedServiceAndItsMethodTypesResolve) {
  this->StartServer();
  ReflectionClient<TypeParam> reflection(this->channel_);
  auto listed = reflection.ListServices();
  ASSERT_TRUE(listed.ok()) << listed.status().ToString();
  ASSERT_GE(listed->size(), 5u);
  int methods = 0;
  for (const std::string& name : *listed) {
    SCOPED_TRACE(name);
    const Status file = reflection.FileContainingSymbol(name);
    ASSERT_TRUE(file.ok()) << file.ToString();
    const google::protobuf::ServiceDescriptor* service = reflection.pool().FindServiceByName(name);
    ASSERT_NE(service, nullptr) << "the files sent for " << name << " do not build";
    EXPECT_GT(service->method_count(), 0);
    for (int i = 0; i < service->method_count(); ++i) {
      const google::protobuf::MethodDescriptor* m = service->method(i);
      ++methods;
      for (const std::string& symbol :
           {m->full_name(), m->input_type()->full_name(), m->output_type()->full_name()}) {
        const Status found = reflection.FileContainingSymbol(symbol);
        EXPECT_TRUE(found.ok()) << symbol << ": " << found.ToString();
      }
      EXPECT_NE(reflection.pool().FindMessageTypeByName(m->input_type()->full_name()), nullptr);
      EXPECT_NE(reflection.pool().FindMessageTypeByName(m->output_type()->full_name()), nullptr);
    }
  }
  EXPECT_GE(methods, 25);  // Fleet 5, Admin 17, Health 2, reflection 1 + 1
}

TYPED_TEST(ReflectionTest, UnknownSymbolIsNotFoundAndTheStreamGoesOn) {
  this->StartServer();
  ReflectionClient<TypeParam> reflection(this->channel_);
  const Status missing = reflection.FileContainingSymbol("valet.v1.NoSuchService");
  EXPECT_EQ(missing.code(), Code::kNotFound) << missing.ToString();
  EXPECT_TRUE(reflection.FileContainingSymbol("valet.v1.Fleet").ok());
}

TEST_F(LifecycleTest, Health_IsServingThenNotServingOnSigterm) {
  StartServer();
  auto stub = health::Health::NewStub(channel_);
  {
    grpc::ClientContext ctx;
    health::HealthCheckRequest req;
    req.set_service("valet.v1.Fleet");
    health::HealthCheckResponse resp;
    ASSERT_TRUE(stub->Check(&ctx, req, &resp).ok());
    EXPECT_EQ(resp.status(), health::HealthCheckResponse::SERVING);
  }
  {
    grpc::ClientContext ctx;
    health::HealthCheckRequest req;
    req.set_service("valet.v1.NoSuchService");
    health::HealthCheckResponse resp;
    EXPECT_EQ(stub->Check(&ctx, req, &resp).error_code(), grpc::StatusCode::NOT_FOUND);
  }
  // The whole server and each service go NOT_SERVING when the drain begins.
  grpc::ClientContext all_ctx;
  auto all = stub->Watch(&all_ctx, health::HealthCheckRequest{});
  grpc::ClientContext fleet_ctx;
  health::HealthCheckRequest fleet_req;
  fleet_req.set_service("valet.v1.Fleet");
  auto fleet = stub->Watch(&fleet_ctx, fleet_req);
  health::HealthCheckResponse resp;
  ASSERT_TRUE(all->Read(&resp));
  EXPECT_EQ(resp.status(), health::HealthCheckResponse::SERVING);
  ASSERT_TRUE(fleet->Read(&resp));
  EXPECT_EQ(resp.status(), health::HealthCheckResponse::SERVING);
  kill(server_->pid(), SIGTERM);
  ASSERT_TRUE(all->Read(&resp));
  EXPECT_EQ(resp.status(), health::HealthCheckResponse::NOT_SERVING);
  ASSERT_TRUE(fleet->Read(&resp));
  EXPECT_EQ(resp.status(), health::HealthCheckResponse::NOT_SERVING);
  all_ctx.TryCancel();
  fleet_ctx.TryCancel();
  all->Finish();
  fleet->Finish();
  StopServer();
}

TEST_F(LifecycleTest, Restart_KeepsHoldsAndGrantsAndCarsResync) {
  StartServer();
  std::int64_t grant_id = 0;
  {
    auto a = Car("car-a", 1);
    auto b = Car("car-b", 2);
    v1::ReservePathReply r;
    ASSERT_TRUE(a->ReservePath({1, 6, 10, 14}, false, &r).ok());
    grant_id = r.grant().grant_id();
    ASSERT_TRUE(a->Arrive(6).ok());
    ASSERT_TRUE(a->Release(1).ok());
    StopServer();
  }
  StartServer();
  auto v = Vertices();
  EXPECT_EQ(v[1].state(), v1::VERTEX_FREE);
  EXPECT_EQ(v[6].state(), v1::VERTEX_OCCUPIED);
  EXPECT_EQ(v[6].holder(), "car-a");
  EXPECT_EQ(v[10].state(), v1::VERTEX_RESERVED);
  EXPECT_EQ(v[14].grant_id(), grant_id);
  EXPECT_EQ(v[2].holder(), "car-b");
  auto cars = Cars();
  EXPECT_EQ(cars["car-a"].state(), v1::CAR_DISCONNECTED);
  EXPECT_EQ(cars["car-a"].grant().grant_id(), grant_id);
  // car-a comes back where it stands and carries on with its grant.
  auto a = Car("car-a", 6);
  EXPECT_TRUE(a->welcome().resumed());
  EXPECT_EQ(a->epoch(), 2);
  EXPECT_EQ(a->welcome().grant().grant_id(), grant_id);
  ASSERT_TRUE(a->Arrive(10).ok());
  v1::ReportArrivalReply done;
  ASSERT_TRUE(a->Arrive(14, &done).ok());
  EXPECT_TRUE(done.grant_done());
}

TEST_F(LifecycleTest, Restart_ACarThatDoesNotReconnectIsMarkedLost) {
  StartServer(SeedLotWith("heartbeat_timeout_s = 0.5"));
  {
    auto a = Car("car-a", 1);
    StopServer();
  }
  StartServer(SeedLotWith("heartbeat_timeout_s = 0.5"));
  ASSERT_TRUE(Eventually([&] { return Cars()["car-a"].state() == v1::CAR_LOST; }));
  EXPECT_EQ(Vertices()[1].state(), v1::VERTEX_QUARANTINED);
}

TEST_F(LifecycleTest, Sigterm_WithOpenStreamsAndAWaitingCallExitsWithinTheDrainDeadline) {
  StartServer(BundledLot("seed-16"), {"--drain-timeout-ms", "1500"});
  auto a = Car("car-a", 14);
  auto b = Car("car-b", 1);
  auto standing = Car("car-c", 6);
  // car-a is granted its way out of 14 and never drives it: car-b may ask
  // for 14 (figure-9 precedence; a parked car's spot is refused), and waits
  // for car-c, standing on 6 (with pipelining it follows car-a onto 10 and 14).
  v1::ReservePathReply away;
  ASSERT_TRUE(a->ReservePath({14, 10, 9}, false, &away).ok());
  auto waiting = std::async(std::launch::async, [&] {
    v1::ReservePathReply r;
    return b->ReserveTarget(14, true, &r, 60s);
  });
  ASSERT_TRUE(Eventually([&] { return Cars()["car-b"].state() == v1::CAR_WAITING; }));
  grpc::ClientContext watch_ctx;
  auto watch = admin_->WatchEvents(&watch_ctx, v1::WatchEventsRequest{});
  watch->WaitForInitialMetadata();

  const auto start = std::chrono::steady_clock::now();
  const auto code = server_->Stop(SIGTERM, 10s);
  ASSERT_TRUE(code.has_value()) << "no exit within 10 s of SIGTERM";
  EXPECT_EQ(*code, 0);
  EXPECT_LT(std::chrono::steady_clock::now() - start, 5s);
  server_.reset();
  // Every stream was told, not just cut.
  ASSERT_TRUE(a->AwaitEnd());
  EXPECT_TRUE(a->Await([](const v1::ServerCommand& c) { return c.has_shutdown(); }, 0ms));
  EXPECT_EQ(waiting.get().error_code(), grpc::StatusCode::UNAVAILABLE);
  v1::Event e;
  while (watch->Read(&e)) {
  }
  EXPECT_EQ(watch->Finish().error_code(), grpc::StatusCode::UNAVAILABLE);
  // The waiting request was withdrawn before the database closed.
  auto source = SqliteAuditSource::Open(db());
  ASSERT_TRUE(source.ok());
  int withdrawn = 0;
  AuditQuery q;
  q.kind = AuditKind::kWithdraw;
  ASSERT_TRUE((*source)->ReadAudit(q, [&](const AuditRecord&) { return ++withdrawn, true; }).ok());
  EXPECT_EQ(withdrawn, 1);
}

}  // namespace
}  // namespace valet::testing
