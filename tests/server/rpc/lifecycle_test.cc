// The server as a process: reflection and health as grpcurl sees them,
// restart on the same database, and SIGTERM with open streams.
#include <future>

#include "grpc/health/v1/health.grpc.pb.h"
#include "grpc/reflection/v1alpha/reflection.grpc.pb.h"
#include "tests/server/rpc/rpc_fixture.h"

namespace valet::testing {
namespace {

namespace reflection = grpc::reflection::v1alpha;
namespace health = grpc::health::v1;

class LifecycleTest : public RpcTest {};

TEST_F(LifecycleTest, Reflection_ListsFleetAdminHealthAndReflection) {
  StartServer();
  auto stub = reflection::ServerReflection::NewStub(channel_);
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + 10s);
  auto stream = stub->ServerReflectionInfo(&ctx);
  reflection::ServerReflectionRequest req;
  req.set_list_services("");
  ASSERT_TRUE(stream->Write(req));
  reflection::ServerReflectionResponse resp;
  ASSERT_TRUE(stream->Read(&resp));
  std::set<std::string> names;
  for (const auto& s : resp.list_services_response().service()) names.insert(s.name());
  EXPECT_EQ(names.count("valet.v1.Admin"), 1u);
  EXPECT_EQ(names.count("valet.v1.Fleet"), 1u);
  EXPECT_EQ(names.count("grpc.health.v1.Health"), 1u);
  EXPECT_EQ(names.count("grpc.reflection.v1alpha.ServerReflection"), 1u);
  // grpcurl also needs each service's descriptor, with its imports.
  req.set_file_containing_symbol("valet.v1.Admin");
  ASSERT_TRUE(stream->Write(req));
  ASSERT_TRUE(stream->Read(&resp));
  EXPECT_GE(resp.file_descriptor_response().file_descriptor_proto_size(), 1);
  stream->WritesDone();
  EXPECT_TRUE(stream->Finish().ok());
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
  grpc::ClientContext ctx;
  auto watch = stub->Watch(&ctx, health::HealthCheckRequest{});
  health::HealthCheckResponse resp;
  ASSERT_TRUE(watch->Read(&resp));
  EXPECT_EQ(resp.status(), health::HealthCheckResponse::SERVING);
  kill(server_->pid(), SIGTERM);
  ASSERT_TRUE(watch->Read(&resp));
  EXPECT_EQ(resp.status(), health::HealthCheckResponse::NOT_SERVING);
  ctx.TryCancel();
  watch->Finish();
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
  q.kind = "withdraw";
  ASSERT_TRUE((*source)->ReadAudit(q, [&](const AuditRecord&) { return ++withdrawn, true; }).ok());
  EXPECT_EQ(withdrawn, 1);
}

}  // namespace
}  // namespace valet::testing
