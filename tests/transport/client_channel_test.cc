// The client TLS flags' checks, before any connection: pairs that must come
// together, TLS-only flags without TLS, and files that are not PEM.
#include "transport/client_channel.h"

#include <gtest/gtest.h>

#include "tests/support/temp_dir.h"

namespace valet::transport {
namespace {

TEST(ClientChannel, PlaintextWithoutTlsFlags) {
  const ClientTls none;
  EXPECT_FALSE(none.enabled());
  auto channel = OpenChannel("127.0.0.1:1", none);
  ASSERT_TRUE(channel.ok()) << channel.status().ToString();
  EXPECT_NE(*channel, nullptr);
}

TEST(ClientChannel, CertificateAndKeyComeTogether) {
  ClientTls cert_only;
  cert_only.cert = "car.pem";
  const auto a = LoadClientTls(cert_only);
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.status().message().find("--tls-cert is given without --tls-key"), std::string::npos)
      << a.status().message();
  ClientTls key_only;
  key_only.key = "car.key";
  const auto b = LoadClientTls(key_only);
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.status().message().find("--tls-key is given without --tls-cert"), std::string::npos);
}

TEST(ClientChannel, ServerNameNeedsTls) {
  ClientTls name_only;
  name_only.server_name = "localhost";
  const auto refused = LoadClientTls(name_only);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.status().message().find("--tls-ca"), std::string::npos);
}

TEST(ClientChannel, FilesMustBeReadablePem) {
  testing::TempDir dir;
  ClientTls missing;
  missing.ca = dir.File("absent.pem");
  const auto a = LoadClientTls(missing);
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.status().message().find("--tls-ca " + dir.File("absent.pem")), std::string::npos)
      << a.status().message();
  ClientTls not_pem;
  not_pem.ca = dir.Write("ca.pem", "hello\n").string();
  const auto b = LoadClientTls(not_pem);
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.status().message().find("not a PEM file"), std::string::npos);
}

}  // namespace
}  // namespace valet::transport
