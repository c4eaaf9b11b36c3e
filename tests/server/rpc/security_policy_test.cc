// The access policy's pure parts, without a server: the listen-address
// rule, the flag combinations valet-server refuses, the operator token file,
// the bearer check and the car identity check.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include "server/rpc/access_policy.h"
#include "server/rpc/convert.h"
#include "tests/support/temp_dir.h"

namespace valet::rpc {
namespace {

const std::string kToken = "0123456789abcdef-operator";
const std::string kOther = "fedcba9876543210-operator";

TEST(LoopbackListen, AcceptsOnlyAddressesOfThisMachine) {
  for (const char* ok : {"127.0.0.1:50051", "127.0.0.1:0", "127.1.2.3:9", "localhost:50051",
                         "LocalHost:1", "[::1]:50051", "::1:50051"}) {
    EXPECT_TRUE(IsLoopbackListen(ok)) << ok;
  }
  for (const char* bad : {"0.0.0.0:50051", "[::]:50051", "192.168.1.10:50051", "10.0.0.1:1",
                          "128.0.0.1:1", "valet.example:50051", "localhost.example:1", "[::2]:1",
                          "::ffff:127.0.0.1:1", "", ":50051", "unix:/tmp/valet"}) {
    EXPECT_FALSE(IsLoopbackListen(bad)) << bad;
  }
}

SecurityConfig Tls(bool with_ca = false) {
  SecurityConfig s;
  s.tls_cert = "server.pem";
  s.tls_key = "server.key";
  if (with_ca) s.tls_ca = "ca.pem";
  return s;
}

TEST(ServingSecurity, PlaintextOnlyOnLoopback) {
  EXPECT_TRUE(CheckServingSecurity("127.0.0.1:0", {}, false).ok());
  EXPECT_TRUE(CheckServingSecurity("[::1]:0", {}, true).ok());
  const Status refused = CheckServingSecurity("0.0.0.0:50051", {}, true);
  EXPECT_EQ(refused.code(), Code::kInvalidArgument);
  EXPECT_NE(refused.message().find("--tls-cert"), std::string::npos) << refused.message();
  EXPECT_NE(refused.message().find("--tls-key"), std::string::npos) << refused.message();
  EXPECT_NE(refused.message().find("0.0.0.0:50051"), std::string::npos) << refused.message();
}

TEST(ServingSecurity, CertificateAndKeyComeTogether) {
  SecurityConfig cert_only;
  cert_only.tls_cert = "server.pem";
  const Status a = CheckServingSecurity("127.0.0.1:0", cert_only, false);
  EXPECT_EQ(a.code(), Code::kInvalidArgument);
  EXPECT_NE(a.message().find("without --tls-key"), std::string::npos) << a.message();
  SecurityConfig key_only;
  key_only.tls_key = "server.key";
  const Status b = CheckServingSecurity("127.0.0.1:0", key_only, false);
  EXPECT_NE(b.message().find("without --tls-cert"), std::string::npos) << b.message();
  SecurityConfig ca_only;
  ca_only.tls_ca = "ca.pem";
  const Status c = CheckServingSecurity("127.0.0.1:0", ca_only, false);
  EXPECT_EQ(c.code(), Code::kInvalidArgument);
  EXPECT_NE(c.message().find("--tls-ca"), std::string::npos) << c.message();
}

TEST(ServingSecurity, NetworkAddressNeedsTlsAndTokens) {
  EXPECT_TRUE(CheckServingSecurity("127.0.0.1:0", Tls(), false).ok());  // loopback: Admin open
  EXPECT_TRUE(CheckServingSecurity("0.0.0.0:0", Tls(true), true).ok());
  const Status open_admin = CheckServingSecurity("0.0.0.0:0", Tls(true), false);
  EXPECT_EQ(open_admin.code(), Code::kInvalidArgument);
  EXPECT_NE(open_admin.message().find("--operator-tokens"), std::string::npos)
      << open_admin.message();
}

TEST(OperatorTokenFile, OneTokenALineWithCommentsAndBlanks) {
  auto tokens = ParseOperatorTokens(
      "# operators\n\n  " + kToken + "  \r\n#" + kOther + "\n\t" + kOther + "\n", "tokens");
  ASSERT_TRUE(tokens.ok()) << tokens.status().ToString();
  EXPECT_EQ(*tokens, (std::vector<std::string>{kToken, kOther}));
}

TEST(OperatorTokenFile, RefusesEmptyShortOrSpacedTokensWithoutEchoingThem) {
  const auto empty = ParseOperatorTokens("# nothing here\n\n", "ops.tokens");
  EXPECT_EQ(empty.status().code(), Code::kInvalidArgument);
  EXPECT_NE(empty.status().message().find("ops.tokens"), std::string::npos);
  const auto short_one = ParseOperatorTokens(kToken + "\nshort-secret\n", "ops.tokens");
  EXPECT_EQ(short_one.status().code(), Code::kInvalidArgument);
  EXPECT_NE(short_one.status().message().find("ops.tokens:2"), std::string::npos)
      << short_one.status().message();
  EXPECT_EQ(short_one.status().message().find("short-secret"), std::string::npos);
  const auto spaced = ParseOperatorTokens("two words in one token line\n", "ops.tokens");
  EXPECT_EQ(spaced.status().code(), Code::kInvalidArgument);
  EXPECT_EQ(spaced.status().message().find("two words"), std::string::npos);
}

TEST(OperatorTokenFile, RefusesAFileOthersMayReadAndNamesChmod) {
  testing::TempDir dir;
  const std::string path = dir.Write("ops.tokens", kToken + "\n").string();
  ASSERT_EQ(chmod(path.c_str(), 0644), 0);
  const auto open = LoadOperatorTokens(path);
  EXPECT_EQ(open.status().code(), Code::kFailedPrecondition);
  EXPECT_NE(open.status().message().find("chmod 600 " + path), std::string::npos)
      << open.status().message();
  EXPECT_NE(open.status().message().find("0644"), std::string::npos);
  ASSERT_EQ(chmod(path.c_str(), 0600), 0);
  const auto ok = LoadOperatorTokens(path);
  ASSERT_TRUE(ok.ok()) << ok.status().ToString();
  EXPECT_EQ(*ok, std::vector<std::string>{kToken});
  const auto missing = LoadOperatorTokens(dir.File("nope"));
  EXPECT_EQ(missing.status().code(), Code::kNotFound);
  EXPECT_NE(missing.status().message().find(dir.File("nope")), std::string::npos);
}

TEST(BearerCheck, AdmitsOnlyAnAcceptedBearerToken) {
  const OperatorTokens tokens({kToken, kOther});
  ASSERT_TRUE(tokens.enabled());
  const std::string good = "Bearer " + kToken;
  const std::string other = "bearer " + kOther;  // the scheme is case-insensitive
  const std::string wrong = "Bearer " + kToken + "x";
  const std::string prefix = "Bearer " + kToken.substr(0, 10);
  const std::string basic = "Basic " + kToken;
  const std::string bare = kToken;
  EXPECT_EQ(tokens.Check({good}), OperatorVerdict::kAdmitted);
  EXPECT_EQ(tokens.Check({other}), OperatorVerdict::kAdmitted);
  EXPECT_EQ(tokens.Check({}), OperatorVerdict::kMissing);
  EXPECT_EQ(tokens.Check({wrong}), OperatorVerdict::kRejected);
  EXPECT_EQ(tokens.Check({prefix}), OperatorVerdict::kRejected);
  EXPECT_EQ(tokens.Check({basic}), OperatorVerdict::kMalformed);
  EXPECT_EQ(tokens.Check({bare}), OperatorVerdict::kMalformed);
  EXPECT_EQ(tokens.Check({"Bearer "}), OperatorVerdict::kMalformed);
  EXPECT_EQ(tokens.Check({good, good}), OperatorVerdict::kMalformed);
  EXPECT_FALSE(OperatorTokens().enabled());
}

TEST(CarIdentity, ACertificateNamesExactlyOneCar) {
  EXPECT_TRUE(CheckCarIdentity(std::nullopt, "car-2").ok());  // mTLS off: no check
  EXPECT_TRUE(CheckCarIdentity(std::string("car-1"), "car-1").ok());
  const Status other = CheckCarIdentity(std::string("car-1"), "car-2");
  EXPECT_EQ(other.code(), Code::kPermissionDenied);
  EXPECT_EQ(other.message(), "certificate names car 'car-1'; this call is for car 'car-2'");
  EXPECT_EQ(CheckCarIdentity(std::string("car-1"), "car-10").code(), Code::kPermissionDenied);
  EXPECT_EQ(CheckCarIdentity(std::string(), "car-1").code(), Code::kPermissionDenied);
}

// Neither name is echoed whole: a 64 KiB car id (or certificate name) in
// the message would exceed the client's metadata limit and gRPC would reset
// the connection under every stream on it.
TEST(CarIdentity, AHugeNameIsQuotedByItsHeadAndLength) {
  const std::string huge(64 * 1024, 'c');
  const Status call = CheckCarIdentity(std::string("car-1"), huge);
  EXPECT_EQ(call.code(), Code::kPermissionDenied);
  EXPECT_EQ(call.message(), "certificate names car 'car-1'; this call is for car '" +
                                std::string(64, 'c') + "...' (65536 characters)");
  const Status cert = CheckCarIdentity(huge, "car-1");
  EXPECT_EQ(cert.code(), Code::kPermissionDenied);
  EXPECT_LE(cert.message().size(), 200u);
  EXPECT_NE(cert.message().find("(65536 characters); this call is for car 'car-1'"),
            std::string::npos)
      << cert.message();
}

// The refusal of an Admin call is a domain Status (UNAUTHENTICATED) that
// says what is wrong and how to send a token, never the token itself.
TEST(OperatorRefusal, EveryVerdictButAdmittedIsUnauthenticated) {
  EXPECT_TRUE(OperatorRefusal(OperatorVerdict::kAdmitted, false).ok());
  for (const OperatorVerdict v :
       {OperatorVerdict::kMissing, OperatorVerdict::kMalformed, OperatorVerdict::kRejected}) {
    const Status s = OperatorRefusal(v, false);
    EXPECT_EQ(s.code(), Code::kUnauthenticated) << s.ToString();
    EXPECT_EQ(ToGrpc(s).error_code(), grpc::StatusCode::UNAUTHENTICATED);
    EXPECT_EQ(ToGrpc(s).error_message(), s.message());
  }
  EXPECT_NE(OperatorRefusal(OperatorVerdict::kMissing, false).message().find(
                "has none: send metadata `authorization: Bearer TOKEN`"),
            std::string::npos);
  EXPECT_NE(OperatorRefusal(OperatorVerdict::kMissing, true).message().find(
                "a car's certificate alone does not authorise Admin calls"),
            std::string::npos);
  EXPECT_NE(OperatorRefusal(OperatorVerdict::kMalformed, false).message().find(
                "exactly one `Bearer TOKEN` value"),
            std::string::npos);
  EXPECT_NE(OperatorRefusal(OperatorVerdict::kRejected, false).message().find(
                "is not accepted by this valet-server"),
            std::string::npos);
}

// Status -> grpc::Status at the edge: every Code to the grpc::StatusCode of
// the same name, the message passed through.
TEST(StatusMapping, EveryCodeMapsToTheGrpcCodeOfTheSameName) {
  const std::vector<std::pair<Code, grpc::StatusCode>> pairs = {
      {Code::kCancelled, grpc::StatusCode::CANCELLED},
      {Code::kInvalidArgument, grpc::StatusCode::INVALID_ARGUMENT},
      {Code::kDeadlineExceeded, grpc::StatusCode::DEADLINE_EXCEEDED},
      {Code::kNotFound, grpc::StatusCode::NOT_FOUND},
      {Code::kAlreadyExists, grpc::StatusCode::ALREADY_EXISTS},
      {Code::kPermissionDenied, grpc::StatusCode::PERMISSION_DENIED},
      {Code::kResourceExhausted, grpc::StatusCode::RESOURCE_EXHAUSTED},
      {Code::kFailedPrecondition, grpc::StatusCode::FAILED_PRECONDITION},
      {Code::kAborted, grpc::StatusCode::ABORTED},
      {Code::kOutOfRange, grpc::StatusCode::OUT_OF_RANGE},
      {Code::kInternal, grpc::StatusCode::INTERNAL},
      {Code::kUnavailable, grpc::StatusCode::UNAVAILABLE},
      {Code::kDataLoss, grpc::StatusCode::DATA_LOSS},
      {Code::kUnauthenticated, grpc::StatusCode::UNAUTHENTICATED},
  };
  EXPECT_TRUE(ToGrpc(Status::Ok()).ok());
  for (const auto& [code, grpc_code] : pairs) {
    const grpc::Status g = ToGrpc(Status(code, "why"));
    EXPECT_EQ(g.error_code(), grpc_code) << CodeName(code);
    EXPECT_EQ(g.error_message(), "why") << CodeName(code);
  }
  EXPECT_EQ(ToGrpc(Status::Unauthenticated("no token")).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
}

TEST(SecurityLine, SaysPlaintextLoopbackOrTlsAndTokens) {
  const std::string plain = DescribeSecurity("127.0.0.1:0", {});
  EXPECT_NE(plain.find("transport=plaintext reach=loopback-only"), std::string::npos) << plain;
  EXPECT_NE(plain.find("admin=open"), std::string::npos) << plain;
  SecurityConfig m = Tls(true);
  m.operator_tokens = {kToken};
  m.operator_tokens_file = "ops.tokens";
  const std::string mtls = DescribeSecurity("0.0.0.0:50051", m);
  EXPECT_NE(mtls.find("transport=mtls reach=network"), std::string::npos) << mtls;
  EXPECT_NE(mtls.find("admin=token (1 from ops.tokens)"), std::string::npos) << mtls;
  EXPECT_EQ(mtls.find(kToken), std::string::npos);
}

}  // namespace
}  // namespace valet::rpc
