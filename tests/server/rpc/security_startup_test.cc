// valet-server refuses to start with unsafe or incomplete security flags:
// exit 2 for a flag combination (the message names the flag to add), exit 1
// for a file it cannot use (the message names the file). Every refusal
// happens before the server binds anything.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>

#include "tests/support/process.h"
#include "tests/support/temp_dir.h"
#include "tests/support/test_certs.h"

namespace valet::testing {
namespace {

using namespace std::chrono_literals;

const std::string kLot = std::string(VALET_SOURCE_DIR) + "/lots/seed-16.toml";

class SecurityStartupTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string why;
    ASSERT_TRUE(MakeTestCerts(dir_.path().string(), &certs_, &why)) << why;
  }

  struct Exit {
    std::optional<int> code;
    std::string log;
  };

  // valet-server with `flags` (after --db and --lot), expected to exit at once.
  Exit Run(std::vector<std::string> flags) {
    flags.insert(flags.begin(), {"--db", dir_.File("valet.db"), "--lot", kLot});
    std::string why;
    auto child = ChildProcess::Start({.binary = VALET_SERVER_BIN,
                                      .args = flags,
                                      .log = dir_.File("run.log"),
                                      .listening_prefix = ""},
                                     &why);
    EXPECT_TRUE(child) << why;
    if (!child) return {};
    Exit e;
    e.code = child->Wait(30s);
    e.log = child->Log();
    std::remove(dir_.File("run.log").c_str());
    return e;
  }

  std::string Tokens(const std::string& content, mode_t mode) {
    const std::string path = dir_.Write("ops.tokens", content).string();
    chmod(path.c_str(), mode);
    return path;
  }

  std::vector<std::string> Tls() const {
    return {"--tls-cert", certs_.server.cert, "--tls-key", certs_.server.key};
  }

  TempDir dir_;
  TestCerts certs_;
};

#define EXPECT_EXIT_WITH(exit, want, text)                                       \
  do {                                                                           \
    const Exit e_ = (exit);                                                      \
    ASSERT_TRUE(e_.code.has_value()) << "valet-server kept running\n" << e_.log; \
    EXPECT_EQ(*e_.code, want) << e_.log;                                         \
    EXPECT_NE(e_.log.find(text), std::string::npos) << e_.log;                   \
  } while (0)

TEST_F(SecurityStartupTest, PlaintextOnANetworkAddressIsRefused) {
  EXPECT_EXIT_WITH(Run({"--listen", "0.0.0.0:0"}), 2, "--tls-cert PEM --tls-key PEM");
  EXPECT_EXIT_WITH(Run({"--listen", "0.0.0.0:0"}), 2, "0.0.0.0:0 is not a loopback address");
}

TEST_F(SecurityStartupTest, HalfATlsConfigurationIsRefused) {
  EXPECT_EXIT_WITH(Run({"--listen", "127.0.0.1:0", "--tls-cert", certs_.server.cert}), 2,
                   "--tls-cert is given without --tls-key");
  EXPECT_EXIT_WITH(Run({"--listen", "127.0.0.1:0", "--tls-key", certs_.server.key}), 2,
                   "--tls-key is given without --tls-cert");
  EXPECT_EXIT_WITH(Run({"--listen", "127.0.0.1:0", "--tls-ca", certs_.ca}), 2,
                   "--tls-ca (require client certificates) needs TLS itself");
}

TEST_F(SecurityStartupTest, TlsOnANetworkAddressWithoutTokensIsRefused) {
  std::vector<std::string> flags = {"--listen", "0.0.0.0:0", "--tls-ca", certs_.ca};
  for (const auto& f : Tls()) flags.push_back(f);
  EXPECT_EXIT_WITH(Run(flags), 2, "no --operator-tokens FILE is given");
}

TEST_F(SecurityStartupTest, AnUnusableTokenFileIsRefusedByName) {
  const std::string open = Tokens("an-operator-token-0123456789\n", 0644);
  EXPECT_EXIT_WITH(Run({"--listen", "127.0.0.1:0", "--operator-tokens", open}), 1,
                   "run `chmod 600 " + open + "`");
  const std::string empty = Tokens("# nobody yet\n\n", 0600);
  EXPECT_EXIT_WITH(Run({"--listen", "127.0.0.1:0", "--operator-tokens", empty}), 1,
                   empty + " holds no operator token");
  const std::string missing = dir_.File("absent.tokens");
  EXPECT_EXIT_WITH(Run({"--listen", "127.0.0.1:0", "--operator-tokens", missing}), 1,
                   "cannot read the operator token file " + missing);
}

TEST_F(SecurityStartupTest, AnUnusablePemFileIsRefusedByName) {
  const std::string garbage = dir_.Write("server-garbage.pem", "not a certificate\n").string();
  EXPECT_EXIT_WITH(
      Run({"--listen", "127.0.0.1:0", "--tls-cert", garbage, "--tls-key", certs_.server.key}), 1,
      "--tls-cert " + garbage + ": not a PEM file");
  const std::string missing = dir_.File("absent-ca.pem");
  std::vector<std::string> flags = {"--listen", "127.0.0.1:0", "--tls-ca", missing};
  for (const auto& f : Tls()) flags.push_back(f);
  EXPECT_EXIT_WITH(Run(flags), 1, "--tls-ca " + missing + ": cannot read the file");
}

TEST_F(SecurityStartupTest, PlaintextLoopbackSaysSoAndWarnsThatAdminIsOpen) {
  std::string why;
  auto server = ChildProcess::Start(
      {.binary = VALET_SERVER_BIN,
       .args = {"--listen", "127.0.0.1:0", "--db", dir_.File("valet.db"), "--lot", kLot},
       .log = dir_.File("server.log"),
       .listening_prefix = "valet-server listening on "},
      &why);
  ASSERT_TRUE(server) << why;
  const std::string log = server->Log();
  EXPECT_NE(log.find("event=security transport=plaintext reach=loopback-only"), std::string::npos)
      << log;
  EXPECT_NE(log.find("warning event=admin_open"), std::string::npos) << log;
  EXPECT_EQ(server->Stop(SIGTERM, 30s), std::optional<int>(0));
}

}  // namespace
}  // namespace valet::testing
