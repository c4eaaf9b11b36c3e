// valetctl against a valet-server with mTLS and operator tokens: the TLS
// flags and --token-file (or $VALET_OPERATOR_TOKEN) get an operator in; a
// missing or wrong token exits 1 naming --token-file; plaintext against TLS
// exits 3 naming --tls-ca; a token file others may read exits 2.
#include <sys/stat.h>

#include "tests/support/test_certs.h"
#include "tests/tools/ctl_fixture.h"
#include "transport/client_channel.h"

namespace valet::testing {
namespace {

const std::string kToken = "valetctl-test-token-4c2d8e0f";

class CtlSecurityTest : public CtlTest {
 protected:
  void SetUp() override {
    std::string why;
    ASSERT_TRUE(MakeTestCerts(dir_.path().string(), &certs_, &why)) << why;
    tokens_ = Private("server.tokens", "# operators\n" + kToken + "\n");
    StartServer({"--tls-cert", certs_.server.cert, "--tls-key", certs_.server.key, "--tls-ca",
                 certs_.ca, "--operator-tokens", tokens_});
  }

  std::string Private(const std::string& name, const std::string& content) {
    const std::string path = dir_.Write(name, content).string();
    chmod(path.c_str(), 0600);
    return path;
  }

  // The operator's TLS flags.
  std::vector<std::string> Tls() const {
    const CertPair& op = certs_.client("operator");
    return {"--tls-ca", certs_.ca, "--tls-cert", op.cert, "--tls-key", op.key};
  }
  ProcessResult Secure(std::vector<std::string> args, const std::vector<std::string>& extra) {
    std::vector<std::string> all = Tls();
    all.insert(all.end(), extra.begin(), extra.end());
    all.insert(all.end(), args.begin(), args.end());
    return Ctl(all);
  }

  // car-1 on its own certificate, at `vertex`.
  std::unique_ptr<CarClient> Car1(std::int32_t vertex) {
    transport::ClientTls tls{certs_.ca, certs_.client("car-1").cert, certs_.client("car-1").key,
                             ""};
    auto channel = transport::OpenChannel(address_, tls);
    EXPECT_TRUE(channel.ok());
    auto car = std::make_unique<CarClient>(*channel, "car-1");
    const grpc::Status s = car->Open(vertex);
    EXPECT_TRUE(s.ok()) << s.error_message();
    return car;
  }

  TestCerts certs_;
  std::string tokens_;
};

TEST_F(CtlSecurityTest, TlsFlagsAndTokenFileListCars) {
  auto car = Car1(1);
  const std::string token_file = Private("my.token", kToken + "\n");
  const ProcessResult r = Secure({"cars", "--format", "json"}, {"--token-file", token_file});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = JsonLines(r.out);
  ASSERT_EQ(rows.size(), 1u) << r.out;
  EXPECT_EQ(rows[0]["car"], "car-1");
}

TEST_F(CtlSecurityTest, TheTokenMayComeFromTheEnvironmentButTheFileWins) {
  auto car = Car1(1);
  const std::vector<std::string> env = {"VALET_OPERATOR_TOKEN=" + kToken};
  std::vector<std::string> argv = {VALETCTL_BIN, "--server", address_};
  for (const auto& f : Tls()) argv.push_back(f);
  argv.push_back("cars");
  const ProcessResult from_env = RunProcess(argv, kWait, env);
  EXPECT_EQ(from_env.exit_code, 0) << from_env.err;
  EXPECT_NE(from_env.out.find("car-1"), std::string::npos) << from_env.out;
  // A wrong --token-file beats the right variable.
  argv.insert(argv.end() - 1, {"--token-file", Private("wrong.token", "not-the-token-at-all\n")});
  const ProcessResult file_wins = RunProcess(argv, kWait, env);
  EXPECT_EQ(file_wins.exit_code, 1) << file_wins.err;
}

TEST_F(CtlSecurityTest, AMissingOrWrongTokenExits1NamingTokenFile) {
  const ProcessResult none = Secure({"cars"}, {});
  EXPECT_EQ(none.exit_code, 1) << none.err;
  EXPECT_NE(none.err.find("UNAUTHENTICATED"), std::string::npos) << none.err;
  EXPECT_NE(none.err.find("--token-file FILE"), std::string::npos) << none.err;
  const ProcessResult wrong =
      Secure({"block", "9", "--reason", "test"},
             {"--token-file", Private("wrong.token", "not-the-token-at-all\n")});
  EXPECT_EQ(wrong.exit_code, 1) << wrong.err;
  EXPECT_NE(wrong.err.find("is not accepted"), std::string::npos) << wrong.err;
  EXPECT_NE(wrong.err.find("--token-file"), std::string::npos) << wrong.err;
  EXPECT_EQ(wrong.err.find(kToken), std::string::npos);
}

TEST_F(CtlSecurityTest, WatchSendsTheTokenToo) {
  const std::string token_file = Private("my.token", kToken + "\n");
  std::vector<std::string> argv = {VALETCTL_BIN, "--server", address_};
  for (const auto& f : Tls()) argv.push_back(f);
  const std::vector<std::string> watch_args = {"--token-file", token_file, "watch", "--format",
                                               "json"};
  argv.insert(argv.end(), watch_args.begin(), watch_args.end());
  auto watch = Spawn(argv);
  ASSERT_TRUE(watch);
  ASSERT_TRUE(watch->WaitForLog("watching events at " + address_, kWait)) << watch->Log();
  auto car = Car1(1);
  ASSERT_TRUE(watch->WaitForStdout("\"car\":\"car-1\"", kWait)) << watch->Stdout() << watch->Log();
  EXPECT_EQ(watch->Stop(SIGINT, kWait), std::optional<int>(0)) << watch->Log();

  const ProcessResult refused = Secure({"watch"}, {});
  EXPECT_EQ(refused.exit_code, 1) << refused.err;
  EXPECT_NE(refused.err.find("--token-file"), std::string::npos) << refused.err;
}

TEST_F(CtlSecurityTest, PlaintextAgainstTlsExits3NamingTlsCa) {
  const ProcessResult r = Ctl({"cars"});
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("pass --tls-ca PEM"), std::string::npos) << r.err;
  // TLS, but the server's certificate does not name the one asked for.
  const ProcessResult wrong_name = Secure({"cars"}, {"--tls-server-name", "valet.elsewhere"});
  EXPECT_EQ(wrong_name.exit_code, 3) << wrong_name.err;
  EXPECT_NE(wrong_name.err.find("the TLS handshake failed"), std::string::npos) << wrong_name.err;
  EXPECT_NE(wrong_name.err.find("--tls-server-name"), std::string::npos) << wrong_name.err;
}

TEST_F(CtlSecurityTest, ACarsCertificateWithoutTokenCannotOperate) {
  const CertPair& car = certs_.client("car-1");
  const ProcessResult r =
      Ctl({"--tls-ca", certs_.ca, "--tls-cert", car.cert, "--tls-key", car.key, "cars"});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("a car's certificate alone does not authorise Admin calls"),
            std::string::npos)
      << r.err;
}

TEST_F(CtlSecurityTest, BadFlagsAreUsageErrors) {
  const std::string shared = dir_.Write("shared.token", kToken + "\n").string();
  chmod(shared.c_str(), 0644);
  const ProcessResult open = Secure({"cars"}, {"--token-file", shared});
  EXPECT_EQ(open.exit_code, 2) << open.err;
  EXPECT_NE(open.err.find("chmod 600 " + shared), std::string::npos) << open.err;
  const ProcessResult half = Ctl({"--tls-cert", certs_.client("operator").cert, "cars"});
  EXPECT_EQ(half.exit_code, 2) << half.err;
  EXPECT_NE(half.err.find("--tls-cert is given without --tls-key"), std::string::npos) << half.err;
}

}  // namespace
}  // namespace valet::testing
