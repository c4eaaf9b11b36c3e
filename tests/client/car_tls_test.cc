// valet-car as a process over mTLS: a real valet-sim, and a valet-server
// that requires client certificates and operator tokens. The car on its own
// certificate opens its session and drives where the operator sends it; a
// car on another car's certificate is refused and never attached. Every
// wait ends on its event.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include "tests/sim_adapter/sim_process.h"
#include "tests/support/process.h"
#include "tests/support/temp_dir.h"
#include "tests/support/test_certs.h"
#include "transport/client_channel.h"
#include "transport/operator_token.h"
#include "valet/v1/admin.grpc.pb.h"

namespace valet::testing {
namespace {

using namespace std::chrono_literals;

constexpr auto kLong = std::chrono::seconds(60);  // only a failing test waits this long
const std::string kLot = std::string(VALET_SOURCE_DIR) + "/lots/seed-16.toml";
const std::string kToken = "car-tls-test-operator-token-91b7";

class CarTlsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string why;
    ASSERT_TRUE(MakeTestCerts(dir_.path().string(), &certs_, &why)) << why;
    const std::string tokens = dir_.Write("ops.tokens", kToken + "\n").string();
    chmod(tokens.c_str(), 0600);
    sim_ = ChildProcess::Start(
        {.binary = VALET_SIM_BINARY,
         .args = {"--listen", "127.0.0.1:0", "--lot", kLot, "--spawn", "1", "--tick-ms", "50"},
         .log = dir_.File("sim.log"),
         .listening_prefix = "valet-sim listening on "},
        &why);
    ASSERT_TRUE(sim_) << why;
    server_ = ChildProcess::Start(
        {.binary = VALET_SERVER_BIN,
         .args = {"--listen", "127.0.0.1:0", "--db", dir_.File("ledger.db"), "--lot", kLot,
                  "--log-level", "debug", "--tls-cert", certs_.server.cert, "--tls-key",
                  certs_.server.key, "--tls-ca", certs_.ca, "--operator-tokens", tokens},
         .log = dir_.File("server.log"),
         .listening_prefix = "valet-server listening on "},
        &why);
    ASSERT_TRUE(server_) << why;
    const CertPair& op = certs_.client("operator");
    auto channel = transport::OpenChannel(server_->address(), {certs_.ca, op.cert, op.key, ""});
    ASSERT_TRUE(channel.ok()) << channel.status().ToString();
    admin_ = v1::Admin::NewStub(*channel);
  }

  // valet-car for robot 0 as `car`, on `cn`'s certificate.
  void StartCar(const std::string& car, const std::string& cn) {
    std::string why;
    const CertPair& pair = certs_.client(cn);
    car_ = ChildProcess::Start(
        {.binary = VALET_CAR_BIN,
         .args = {"--server", server_->address(), "--sim", sim_->address(), "--robot", "0", "--car",
                  car, "--log-level", "debug", "--tls-ca", certs_.ca, "--tls-cert", pair.cert,
                  "--tls-key", pair.key},
         .log = dir_.File("car.log"),
         .listening_prefix = ""},
        &why);
    ASSERT_TRUE(car_) << why;
  }

  void TearDown() override {
    if (HasFailure()) {
      std::cerr << "--- car.log\n"
                << (car_ ? car_->Log() : "") << "\n--- server.log\n"
                << (server_ ? server_->Log() : "");
    }
  }

  std::optional<v1::CarInfo> FindCar(const std::string& id) {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + 5s);
    transport::AddBearer(ctx, kToken);
    v1::ListCarsReply reply;
    if (!admin_->ListCars(&ctx, {}, &reply).ok()) return std::nullopt;
    for (const auto& c : reply.cars()) {
      if (c.car_id() == id) return c;
    }
    return std::nullopt;
  }

  TempDir dir_;
  TestCerts certs_;
  std::unique_ptr<ChildProcess> sim_, server_, car_;
  std::unique_ptr<v1::Admin::Stub> admin_;
};

TEST_F(CarTlsTest, ACarOnItsOwnCertificateOpensItsSessionAndDrives) {
  StartCar("car-0", "car-0");
  ASSERT_TRUE(Eventually(
      [&] {
        auto car = FindCar("car-0");
        return car && !car->session_id().empty() && car->vertex_id() == 1;
      },
      kLong));
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + 10s);
  transport::AddBearer(ctx, kToken);
  v1::SendCarRequest send;
  send.set_car_id("car-0");
  send.set_target_vertex_id(5);
  send.set_reason("car_tls_test");
  v1::SendCarReply reply;
  const grpc::Status sent = admin_->SendCar(&ctx, send, &reply);
  ASSERT_TRUE(sent.ok()) << sent.error_message();
  // Reservation, arrivals and releases all travel over the car's mTLS channel.
  ASSERT_TRUE(Eventually(
      [&] {
        auto car = FindCar("car-0");
        return car && car->vertex_id() == 5 && car->grant().grant_id() == 0 &&
               car->holds_size() == 1 && car->holds(0) == 5;
      },
      kLong));
  EXPECT_NE(
      car_->Log().find("event=channel car=car-0 server=" + server_->address() + " transport=mtls"),
      std::string::npos)
      << car_->Log();
}

// Retrying cannot help (the certificate is the operator's to fix): the car
// logs the server's refusal, naming both cars, and exits 3 (client/README.md).
TEST_F(CarTlsTest, ACarOnAnotherCarsCertificateIsRefusedAndExits3) {
  StartCar("car-0", "car-1");
  const std::optional<int> exited = car_->Wait(kLong);
  ASSERT_TRUE(exited.has_value()) << "valet-car still runs: it retries a refusal";
  EXPECT_EQ(*exited, 3);
  const std::string log = car_->Log();
  EXPECT_NE(log.find("certificate names car 'car-1'; this call is for car 'car-0'"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("event=refused car=car-0 code=PERMISSION_DENIED"), std::string::npos) << log;
  // Said hello once: the server refused one Drive, not one every few seconds.
  const std::string server = server_->Log();
  std::size_t refusals = 0;
  for (auto at = server.find("event=drive_refused car=car-0"); at != std::string::npos;
       at = server.find("event=drive_refused car=car-0", at + 1)) {
    ++refusals;
  }
  EXPECT_EQ(refusals, 1u) << server;
  EXPECT_FALSE(FindCar("car-0").has_value());
}

}  // namespace
}  // namespace valet::testing
