// valet-server on PostgreSQL (--db postgresql://…) and valetctl's offline
// commands on the same URI: the audit read in place agrees with the live
// server, audit verify passes on the server's log, and a row altered by hand
// is named exactly as on SQLite: the canonical content and the chain do not
// depend on the backend.
#include "server/store/pg_conn.h"
#include "tests/support/pg_cluster.h"
#include "tests/tools/ctl_fixture.h"

namespace valet::testing {
namespace {

[[maybe_unused]] ::testing::Environment* const kPgCluster =
    ::testing::AddGlobalTestEnvironment(new PgClusterEnvironment);

class PgCtlTest : public CtlTest {
 protected:
  void SetUp() override {
    std::string why;
    PgCluster* cluster = PgClusterEnvironment::Get(&why);
    ASSERT_NE(cluster, nullptr) << why;
    db_spec_ = cluster->CreateDatabase(&why);
    ASSERT_FALSE(db_spec_.empty()) << why;
    StartServer();
  }

  void MakeHistory() {
    car_ = CarWithGrant("car-1", {5, 6, 10, 13});
    ASSERT_TRUE(car_->Arrive(6).ok());
    ASSERT_TRUE(car_->Release(5).ok());
    ASSERT_CTL_OK(Ctl({"block", "9", "--reason", "puddle"}));
    ASSERT_CTL_OK(Ctl({"unblock", "9", "--reason", "dry"}));
  }

  // SQL on the database as its owner would run it, the server stopped.
  void Sql(const std::string& sql) {
    auto conn = pg::Connection::Open(db());
    ASSERT_TRUE(conn.ok()) << conn.status().ToString();
    Status s = conn->Exec(sql);
    ASSERT_TRUE(s.ok()) << s.ToString();
  }

  std::unique_ptr<TestCar> car_;
};

TEST_F(PgCtlTest, AuditOfTheUriAgreesWithTheServerAndVerifies) {
  MakeHistory();
  auto online = Ctl({"audit", "--format", "json"});
  ASSERT_CTL_OK(online);
  auto offline = CtlBare({"audit", "--db", db(), "--format", "json"});
  ASSERT_CTL_OK(offline);
  EXPECT_EQ(offline.out, online.out);
  EXPECT_GE(JsonLines(offline.out).size(), 6u);

  auto verify = CtlBare({"audit", "verify", "--db", db(), "--format", "json"});
  ASSERT_CTL_OK(verify);
  const auto v = JsonLines(verify.out).at(0);
  EXPECT_EQ(v["verdict"], "ok");
  EXPECT_EQ(v["hash_chain"], "intact");
  EXPECT_EQ(v["holds_table"], "matches the replay");
  auto live = Ctl({"audit", "verify", "--format", "json"});
  ASSERT_CTL_OK(live);
  EXPECT_EQ(JsonLines(live.out).at(0)["verdict"], "ok");
}

TEST_F(PgCtlTest, VerifyNamesTheRowAlteredByHand) {
  MakeHistory();
  car_.reset();
  StopServer();
  Sql("ALTER TABLE audit DISABLE TRIGGER audit_is_append_only_update; "
      "UPDATE audit SET detail = 'reason=nothing to see' WHERE seq = 4;");
  auto r = CtlBare({"audit", "verify", "--db", db(), "--format", "json"});
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  const auto v = JsonLines(r.out).at(0);
  EXPECT_EQ(v["verdict"], "BAD");
  EXPECT_EQ(v["first_bad_seq"], 4);
  EXPECT_NE(v["hash_chain"].get<std::string>().find("audit row 4: content does not match its hash"),
            std::string::npos)
      << v["hash_chain"];
}

TEST_F(PgCtlTest, ARestartedServerResumesFromTheDatabase) {
  MakeHistory();
  car_.reset();
  StopServer();
  StartServer();
  auto holds = Ctl({"grants", "--format", "json"});
  ASSERT_CTL_OK(holds);
  EXPECT_NE(holds.out.find("car-1"), std::string::npos) << holds.out;
  auto verify = Ctl({"audit", "verify", "--format", "json"});
  ASSERT_CTL_OK(verify);
  EXPECT_EQ(JsonLines(verify.out).at(0)["verdict"], "ok");
}

}  // namespace
}  // namespace valet::testing
