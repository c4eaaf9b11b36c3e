// Transport security against a real valet-server: mTLS car identity and
// operator tokens, server-only TLS, with certificates made at test time by
// the openssl CLI (tests/support/test_certs.h).
//
// seed-16 edges used here: 1-6 2-6 5-6; vertex 6 has no role (never a
// target), 2 and 5 are parking.
#include <sys/stat.h>

#include <fstream>

#include "grpc/health/v1/health.grpc.pb.h"
#include "tests/server/rpc/rpc_fixture.h"
#include "tests/support/test_certs.h"
#include "transport/client_channel.h"
#include "transport/operator_token.h"

namespace valet::testing {
namespace {

const std::string kToken = "test-operator-token-7f3a9c1e5b";

class SecurityTest : public RpcTest {
 protected:
  void SetUp() override {
    std::string why;
    ASSERT_TRUE(MakeTestCerts(dir_.path().string(), &certs_, &why)) << why;
  }

  // A TLS channel trusting the test CA, with `client`'s certificate when given.
  std::shared_ptr<grpc::Channel> Channel(const CertPair* client, const std::string& ca = "") const {
    transport::ClientTls tls;
    tls.ca = ca.empty() ? certs_.ca : ca;
    if (client != nullptr) {
      tls.cert = client->cert;
      tls.key = client->key;
    }
    auto channel = transport::OpenChannel(server_->address(), tls);
    EXPECT_TRUE(channel.ok()) << channel.status().ToString();
    return channel.ok() ? *channel : nullptr;
  }
  std::shared_ptr<grpc::Channel> As(const std::string& cn) const {
    return Channel(&certs_.client(cn));
  }

  static grpc::Status ListCars(const std::shared_ptr<grpc::Channel>& channel,
                               const std::string& token, v1::ListCarsReply* reply = nullptr) {
    auto admin = v1::Admin::NewStub(channel);
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + 10s);
    if (!token.empty()) transport::AddBearer(ctx, token);
    v1::ListCarsReply ignored;
    return admin->ListCars(&ctx, {}, reply != nullptr ? reply : &ignored);
  }

  // What the operator (its certificate and the token) sees of the cars.
  std::map<std::string, v1::CarInfo> OperatorCars() {
    v1::ListCarsReply reply;
    const grpc::Status s = ListCars(As("operator"), kToken, &reply);
    EXPECT_TRUE(s.ok()) << s.error_message();
    std::map<std::string, v1::CarInfo> out;
    for (const auto& c : reply.cars()) out[c.car_id()] = c;
    return out;
  }

  std::size_t AuditRows() {
    std::size_t rows = 0;
    auto source = SqliteAuditSource::Open(db());
    EXPECT_TRUE(source.ok()) << source.status().ToString();
    if (!source.ok()) return 0;
    EXPECT_TRUE((*source)
                    ->ReadAudit({},
                                [&](const AuditRecord&) {
                                  ++rows;
                                  return true;
                                })
                    .ok());
    return rows;
  }

  // A token file only its owner reads, as valet-server demands.
  std::string TokenFile(const std::string& content) {
    const std::string path = dir_.Write("operators.tokens", content).string();
    chmod(path.c_str(), 0600);
    return path;
  }

  TestCerts certs_;
};

// mTLS (client certificates signed by the test CA required) and one
// accepted operator token.
class MtlsTest : public SecurityTest {
 protected:
  void SetUp() override {
    SecurityTest::SetUp();
    if (HasFatalFailure()) return;
    StartServer(
        BundledLot("seed-16"),
        {"--tls-cert", certs_.server.cert, "--tls-key", certs_.server.key, "--tls-ca", certs_.ca,
         "--operator-tokens", TokenFile("# the operators of the test lot\n" + kToken + "\n")});
  }
};

TEST_F(MtlsTest, LogsItsSecurityAtStart) {
  const std::string log = server_->Log();
  EXPECT_NE(log.find("event=security transport=mtls reach=loopback-only"), std::string::npos)
      << log;
  EXPECT_NE(log.find("cars=certificate-cn admin=token (1 from"), std::string::npos) << log;
  EXPECT_EQ(log.find("event=admin_open"), std::string::npos) << log;
}

TEST_F(MtlsTest, AClientWithoutCertificateIsRefusedInTheHandshakeAndWritesNothing) {
  const std::size_t rows = AuditRows();
  const auto anonymous = Channel(nullptr);
  CarClient car(anonymous, "car-1");
  EXPECT_EQ(car.Open(1).error_code(), grpc::StatusCode::UNAVAILABLE);
  auto fleet = v1::Fleet::NewStub(anonymous);
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + 10s);
  v1::GetMapReply map;
  EXPECT_EQ(fleet->GetMap(&ctx, {}, &map).error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(ListCars(anonymous, kToken).error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_TRUE(OperatorCars().empty());
  EXPECT_EQ(AuditRows(), rows);
}

TEST_F(MtlsTest, ACertificateFromAnotherCaIsRefused) {
  const auto rogue = Channel(&certs_.rogue_car1);
  CarClient car(rogue, "car-1");
  EXPECT_EQ(car.Open(1).error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(ListCars(rogue, kToken).error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_TRUE(OperatorCars().empty());
}

TEST_F(MtlsTest, APlaintextClientIsRefused) {
  const auto plain = grpc::CreateChannel(server_->address(), grpc::InsecureChannelCredentials());
  CarClient car(plain, "car-1");
  EXPECT_EQ(car.Open(1).error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_TRUE(OperatorCars().empty());
}

TEST_F(MtlsTest, ACarCannotOpenASessionAsAnotherCar) {
  const std::size_t rows = AuditRows();
  CarClient impostor(As("car-1"), "car-2");
  EXPECT_RPC_ERROR(impostor.Open(1), PERMISSION_DENIED,
                   "certificate names car 'car-1'; this call is for car 'car-2'");
  // The operator's certificate is no car either.
  CarClient op(As("operator"), "car-2");
  EXPECT_RPC_ERROR(op.Open(1), PERMISSION_DENIED, "certificate names car 'operator'");
  EXPECT_TRUE(OperatorCars().empty());
  EXPECT_EQ(AuditRows(), rows);
  EXPECT_NE(server_->Log().find("event=drive_refused car=car-2"), std::string::npos);
}

// A 64 KiB hello.car_id under mTLS: refused with a short message naming
// the value by its head and length. Echoed whole, the message would exceed
// the client's metadata limit and gRPC would reset the connection, taking
// every other car's stream on it along.
TEST_F(MtlsTest, AHugeCarIdIsRefusedBrieflyAndTheChannelsOtherStreamLives) {
  const auto channel = As("car-1");
  CarClient car1(channel, "car-1");
  ASSERT_TRUE(car1.Open(1).ok());
  const std::size_t rows = AuditRows();
  for (const std::string& id : {std::string(64 * 1024, 'c'), "car-1" + std::string(64 * 1024, 'x')}) {
    CarClient huge(channel, id);
    const grpc::Status refused = huge.Open(1);
    EXPECT_TRUE(refused.error_code() == grpc::StatusCode::INVALID_ARGUMENT ||
                refused.error_code() == grpc::StatusCode::PERMISSION_DENIED)
        << refused.error_code() << ": " << refused.error_message().substr(0, 300);
    EXPECT_LE(refused.error_message().size(), 300u);
    EXPECT_NE(refused.error_message().find("'" + id.substr(0, 64) + "...' (" +
                                           std::to_string(id.size()) + " characters)"),
              std::string::npos)
        << refused.error_message().substr(0, 300);
  }
  // car-1's stream on the same channel still answers: a bad report sent
  // now comes back rejected on it, and the server still has car-1 connected.
  v1::CarReport bad;
  bad.mutable_battery()->set_battery(2);
  ASSERT_TRUE(car1.Report(bad));
  const auto rejected = car1.Await([](const v1::ServerCommand& c) { return c.has_rejected(); });
  ASSERT_TRUE(rejected.has_value()) << "car-1's stream ended";
  EXPECT_EQ(rejected->rejected().report(), "battery");
  auto cars = OperatorCars();
  ASSERT_TRUE(cars.count("car-1"));
  EXPECT_EQ(cars["car-1"].session_id(), car1.session());
  EXPECT_NE(cars["car-1"].state(), v1::CAR_LOST);
  EXPECT_EQ(cars.size(), 1u);
  EXPECT_EQ(AuditRows(), rows);
}

TEST_F(MtlsTest, AnOperatorTokenOnAFleetCallGivesNothingExtra) {
  auto fleet = v1::Fleet::NewStub(As("car-1"));
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + 10s);
  transport::AddBearer(ctx, kToken);
  auto stream = fleet->Drive(&ctx);
  v1::CarReport hello;
  hello.mutable_hello()->set_car_id("car-2");
  hello.mutable_hello()->set_battery(0.8);
  hello.mutable_hello()->set_vertex_id(1);
  stream->Write(hello);
  stream->WritesDone();
  v1::ServerCommand ignored;
  while (stream->Read(&ignored)) {
  }
  EXPECT_RPC_ERROR(stream->Finish(), PERMISSION_DENIED, "certificate names car 'car-1'");
  EXPECT_TRUE(OperatorCars().empty());
}

TEST_F(MtlsTest, ACarCannotTouchAnotherCarsSession) {
  auto car2 = std::make_unique<CarClient>(As("car-2"), "car-2");
  ASSERT_TRUE(car2->Open(1).ok());
  v1::ReservePathReply granted;
  const grpc::Status reserved = car2->ReservePath({1, 6, 2}, false, &granted);
  ASSERT_TRUE(reserved.ok()) << reserved.error_message();

  // car-1's certificate with car-2's session and epoch, each Fleet call.
  CarClient car1(As("car-1"), "car-1");
  v1::ReservePathRequest reserve;
  reserve.set_session_id(car2->session());
  reserve.set_epoch(car2->epoch());
  reserve.mutable_path()->add_vertex_ids(1);
  reserve.mutable_path()->add_vertex_ids(5);
  v1::ReservePathReply reply;
  EXPECT_RPC_ERROR(car1.Reserve(reserve, &reply, 10s), PERMISSION_DENIED,
                   "certificate names car 'car-1'; this call is for car 'car-2'");
  EXPECT_RPC_ERROR(car1.Release(1, car2->session(), car2->epoch()), PERMISSION_DENIED,
                   "this call is for car 'car-2'");
  auto fleet = v1::Fleet::NewStub(As("car-1"));
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + 10s);
  v1::ReportArrivalRequest arrive;
  arrive.set_session_id(car2->session());
  arrive.set_epoch(car2->epoch());
  arrive.set_vertex_id(6);
  v1::ReportArrivalReply arrived;
  EXPECT_RPC_ERROR(fleet->ReportArrival(&ctx, arrive, &arrived), PERMISSION_DENIED,
                   "this call is for car 'car-2'");

  // car-2's holds are as they were: 1, 6 and 2, nothing more, nothing released.
  auto cars = OperatorCars();
  ASSERT_TRUE(cars.count("car-2"));
  EXPECT_EQ(cars["car-2"].vertex_id(), 1);
  auto admin = v1::Admin::NewStub(As("operator"));
  grpc::ClientContext vctx;
  transport::AddBearer(vctx, kToken);
  v1::ListVerticesReply vertices;
  ASSERT_TRUE(admin->ListVertices(&vctx, {}, &vertices).ok());
  for (const auto& v : vertices.vertices()) {
    const bool held = v.vertex_id() == 1 || v.vertex_id() == 6 || v.vertex_id() == 2;
    EXPECT_EQ(v.holder(), held ? "car-2" : "") << "vertex " << v.vertex_id();
  }
  // car-2 itself still drives its grant.
  EXPECT_TRUE(car2->Drive(granted.grant()).ok());
}

TEST_F(MtlsTest, ACarWithItsOwnCertificateDrivesEndToEnd) {
  auto car = std::make_unique<CarClient>(As("car-1"), "car-1");
  ASSERT_TRUE(car->Open(1).ok());
  v1::ReservePathReply reply;
  const grpc::Status reserved = car->ReservePath({1, 6, 2}, false, &reply);
  ASSERT_TRUE(reserved.ok()) << reserved.error_message();
  const grpc::Status drove = car->Drive(reply.grant());  // arrive at 6, 2; release 1, 6
  ASSERT_TRUE(drove.ok()) << drove.error_message();
  auto cars = OperatorCars();
  ASSERT_TRUE(cars.count("car-1"));
  EXPECT_EQ(cars["car-1"].vertex_id(), 2);
  EXPECT_FALSE(cars["car-1"].session_id().empty());
}

// A car reads the lot's map on Fleet; Admin's view of it (which names every
// vertex's holder) is an operator's, like every other Admin call.
TEST_F(MtlsTest, ACarReadsTheMapOnFleetButNotTheOperatorsViewOfIt) {
  auto fleet = v1::Fleet::NewStub(As("car-1"));
  grpc::ClientContext map_ctx;
  v1::GetMapReply map;
  const grpc::Status mapped = fleet->GetMap(&map_ctx, {}, &map);
  ASSERT_TRUE(mapped.ok()) << mapped.error_message();
  EXPECT_EQ(map.vertices_size(), 16);

  auto as_car = v1::Admin::NewStub(As("car-1"));
  {
    grpc::ClientContext ctx;
    v1::GetLotReply lot;
    EXPECT_RPC_ERROR(as_car->GetLot(&ctx, {}, &lot), UNAUTHENTICATED,
                     "a car's certificate alone does not authorise Admin calls");
  }
  {
    grpc::ClientContext ctx;
    v1::ListVerticesReply vertices;
    EXPECT_RPC_ERROR(as_car->ListVertices(&ctx, {}, &vertices), UNAUTHENTICATED,
                     "a car's certificate alone does not authorise Admin calls");
  }
  grpc::ClientContext ctx;
  transport::AddBearer(ctx, kToken);
  v1::ListVerticesReply vertices;
  ASSERT_TRUE(v1::Admin::NewStub(As("operator"))->ListVertices(&ctx, {}, &vertices).ok());
  EXPECT_EQ(vertices.vertices_size(), 16);
}

TEST_F(MtlsTest, AdminNeedsTheOperatorToken) {
  EXPECT_RPC_ERROR(ListCars(As("operator"), ""), UNAUTHENTICATED, "authorization: Bearer TOKEN");
  EXPECT_RPC_ERROR(ListCars(As("operator"), ""), UNAUTHENTICATED, "valetctl --token-file");
  EXPECT_RPC_ERROR(ListCars(As("operator"), kToken + "-wrong"), UNAUTHENTICATED, "is not accepted");
  // A car's credentials cannot call Admin.
  EXPECT_RPC_ERROR(ListCars(As("car-1"), ""), UNAUTHENTICATED,
                   "a car's certificate alone does not authorise Admin calls");
  EXPECT_TRUE(ListCars(As("operator"), kToken).ok());

  auto admin = v1::Admin::NewStub(As("operator"));
  {
    grpc::ClientContext ctx;
    ctx.AddMetadata("authorization", "Basic " + kToken);
    v1::ListCarsReply reply;
    EXPECT_RPC_ERROR(admin->ListCars(&ctx, {}, &reply), UNAUTHENTICATED, "`Bearer TOKEN`");
  }
  {  // a mutation
    grpc::ClientContext ctx;
    v1::BlockVertexRequest block;
    block.set_vertex_id(2);
    block.set_reason("test");
    v1::BlockVertexReply reply;
    EXPECT_EQ(admin->BlockVertex(&ctx, block, &reply).error_code(),
              grpc::StatusCode::UNAUTHENTICATED);
  }
  {  // a stream
    grpc::ClientContext ctx;
    auto reader = admin->QueryAudit(&ctx, {});
    v1::AuditEvent e;
    while (reader->Read(&e)) {
    }
    EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::UNAUTHENTICATED);
  }
  {
    grpc::ClientContext ctx;
    auto reader = admin->WatchEvents(&ctx, {});
    v1::Event e;
    while (reader->Read(&e)) {
    }
    EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::UNAUTHENTICATED);
  }
  // Nothing was blocked; the token never reaches the log.
  auto vertices_admin = v1::Admin::NewStub(As("operator"));
  grpc::ClientContext vctx;
  transport::AddBearer(vctx, kToken);
  v1::ListVerticesReply vertices;
  ASSERT_TRUE(vertices_admin->ListVertices(&vctx, {}, &vertices).ok());
  for (const auto& v : vertices.vertices()) EXPECT_NE(v.state(), v1::VERTEX_BLOCKED);
  StopServer();
  std::ifstream in(dir_.File("server.log"));
  std::stringstream log;
  log << in.rdbuf();
  EXPECT_NE(log.str().find("event=admin_refused rpc=ListCars"), std::string::npos);
  EXPECT_NE(log.str().find("why=unknown_token"), std::string::npos);
  EXPECT_EQ(log.str().find(kToken), std::string::npos) << "the token is in the server's log";
}

TEST_F(MtlsTest, HealthStaysOpenWithoutToken) {
  auto health = grpc::health::v1::Health::NewStub(As("car-1"));
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + 10s);
  grpc::health::v1::HealthCheckRequest request;
  request.set_service("valet.v1.Admin");
  grpc::health::v1::HealthCheckResponse reply;
  const grpc::Status s = health->Check(&ctx, request, &reply);
  ASSERT_TRUE(s.ok()) << s.error_message();
  EXPECT_EQ(reply.status(), grpc::health::v1::HealthCheckResponse::SERVING);
}

// TLS without client certificates, no tokens, on loopback.
class ServerTlsTest : public SecurityTest {
 protected:
  void SetUp() override {
    SecurityTest::SetUp();
    if (HasFatalFailure()) return;
    StartServer(BundledLot("seed-16"),
                {"--tls-cert", certs_.server.cert, "--tls-key", certs_.server.key});
  }
};

TEST_F(ServerTlsTest, PlaintextIsRefusedAndTlsWorks) {
  const auto plain = grpc::CreateChannel(server_->address(), grpc::InsecureChannelCredentials());
  EXPECT_EQ(ListCars(plain, "").error_code(), grpc::StatusCode::UNAVAILABLE);
  CarClient plain_car(plain, "car-1");
  EXPECT_EQ(plain_car.Open(1).error_code(), grpc::StatusCode::UNAVAILABLE);

  const auto tls = Channel(nullptr);
  auto car = std::make_unique<CarClient>(tls, "car-1");
  ASSERT_TRUE(car->Open(1).ok());
  v1::ListCarsReply reply;
  ASSERT_TRUE(ListCars(tls, "", &reply).ok());  // no tokens: Admin open, as the log warns
  ASSERT_EQ(reply.cars_size(), 1);
  EXPECT_EQ(reply.cars(0).car_id(), "car-1");
  const std::string log = server_->Log();
  EXPECT_NE(log.find("event=security transport=tls reach=loopback-only"), std::string::npos);
  EXPECT_NE(log.find("event=admin_open"), std::string::npos);
  EXPECT_NE(log.find("event=cars_unauthenticated"), std::string::npos);
}

TEST_F(ServerTlsTest, TheClientChecksTheServersCertificate) {
  // A CA that did not sign the server's certificate: the client refuses.
  EXPECT_EQ(ListCars(Channel(nullptr, certs_.rogue_ca), "").error_code(),
            grpc::StatusCode::UNAVAILABLE);
  // The certificate names IP 127.0.0.1 and DNS localhost: an override to
  // localhost passes, to any other name fails.
  const std::string port = server_->address().substr(server_->address().rfind(':'));
  for (const auto& [name, ok] :
       std::vector<std::pair<std::string, bool>>{{"localhost", true}, {"valet.elsewhere", false}}) {
    transport::ClientTls tls;
    tls.ca = certs_.ca;
    tls.server_name = name;
    auto channel = transport::OpenChannel(server_->address(), tls);
    ASSERT_TRUE(channel.ok());
    EXPECT_EQ(ListCars(*channel, "").ok(), ok) << name;
  }
  // "localhost:PORT" is checked against DNS:localhost.
  transport::ClientTls by_name;
  by_name.ca = certs_.ca;
  auto channel = transport::OpenChannel("localhost" + port, by_name);
  ASSERT_TRUE(channel.ok());
  EXPECT_TRUE(ListCars(*channel, "").ok());
}

// Plaintext on loopback with tokens: valetctl-style metadata works without TLS.
class PlaintextTokenTest : public SecurityTest {
 protected:
  void SetUp() override {
    SecurityTest::SetUp();
    if (HasFatalFailure()) return;
    StartServer(BundledLot("seed-16"), {"--operator-tokens", TokenFile(kToken + "\n")});
  }
};

TEST_F(PlaintextTokenTest, TheBearerTokenTravelsOverPlaintextLoopback) {
  EXPECT_RPC_ERROR(ListCars(channel_, ""), UNAUTHENTICATED, "needs an operator token");
  EXPECT_TRUE(ListCars(channel_, kToken).ok());
  const std::string log = server_->Log();
  EXPECT_NE(log.find("event=security transport=plaintext reach=loopback-only"), std::string::npos)
      << log;
  // Cars need no token: Fleet is not Admin.
  auto car = Car("car-1", 1);
  EXPECT_FALSE(car->session().empty());
}

}  // namespace
}  // namespace valet::testing
