// valetctl audit against a live server and offline on a copy of its
// database, and audit verify on an intact log and on one altered by hand.
#include <sqlite3.h>

#include "tests/tools/ctl_fixture.h"

namespace valet::testing {
namespace {

class AuditTest : public CtlTest {
 protected:
  // Some history: a grant driven part-way, a block, an unblock, a release.
  void MakeHistory() {
    car_ = CarWithGrant("car-1", {5, 6, 10, 13});
    ASSERT_TRUE(car_->Arrive(6).ok());
    ASSERT_TRUE(car_->Release(5).ok());
    ASSERT_CTL_OK(Ctl({"block", "9", "--reason", "puddle"}));
    ASSERT_CTL_OK(Ctl({"unblock", "9", "--reason", "dry"}));
    auto other = Car("car-2", 4);
    ASSERT_CTL_OK(Ctl({"block", "3", "--reason", "cones"}));
  }

  // Runs SQL on the database (the server stopped), as an attacker with the file would.
  void Sql(const std::string& sql) {
    sqlite3* conn = nullptr;
    ASSERT_EQ(sqlite3_open(db().c_str(), &conn), SQLITE_OK);
    char* error = nullptr;
    const int rc = sqlite3_exec(conn, sql.c_str(), nullptr, nullptr, &error);
    const std::string why = error != nullptr ? error : "";
    sqlite3_free(error);
    sqlite3_close(conn);
    ASSERT_EQ(rc, SQLITE_OK) << why;
  }

  std::unique_ptr<TestCar> car_;
};

TEST_F(AuditTest, Audit_ListsTheLogInEachFormat) {
  MakeHistory();
  auto json = Ctl({"audit", "--format", "json"});
  ASSERT_CTL_OK(json);
  const auto rows = JsonLines(json.out);
  ASSERT_GE(rows.size(), 8u);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i]["seq"], static_cast<int>(i + 1));
    EXPECT_EQ(rows[i]["hash"].get<std::string>().size(), 64u);
    EXPECT_EQ(rows[i]["at"].get<std::string>().back(), 'Z') << "json times are UTC";
  }
  EXPECT_EQ(rows[0]["prev_hash"], std::string(64, '0'));
  EXPECT_EQ(rows[1]["prev_hash"], rows[0]["hash"]);

  auto csv = Ctl({"audit", "--format", "csv"});
  ASSERT_CTL_OK(csv);
  const auto lines = Lines(csv.out);
  EXPECT_EQ(lines.at(0), "seq,at,kind,car,vertex,grant,request,detail,prev_hash,hash");
  EXPECT_EQ(lines.size(), rows.size() + 1);

  auto table = Ctl({"audit"});
  ASSERT_CTL_OK(table);
  const auto t = Lines(table.out);
  EXPECT_EQ(t.at(0).rfind("SEQ  AT ", 0), 0u) << t.at(0);
  EXPECT_NE(t.at(0).find("KIND"), std::string::npos);
  EXPECT_EQ(t.at(0).find("HASH"), std::string::npos) << "hashes are for machines";
  EXPECT_EQ(t.size(), rows.size() + 1);
}

TEST_F(AuditTest, Audit_FiltersByCarVertexKindSeqLimitAndTime) {
  MakeHistory();
  auto all = JsonLines(Ctl({"audit", "--format", "json"}).out);
  ASSERT_FALSE(all.empty());

  auto grants = JsonLines(Ctl({"audit", "--car", "car-1", "--kind", "grant", "--format", "json"}).out);
  ASSERT_EQ(grants.size(), 1u);
  EXPECT_EQ(grants[0]["detail"], "path=5,6,10,13");

  auto v9 = JsonLines(Ctl({"audit", "--vertex", "9", "--format", "json"}).out);
  ASSERT_EQ(v9.size(), 2u);
  EXPECT_EQ(v9[0]["kind"], "block");
  EXPECT_EQ(v9[1]["kind"], "unblock");

  auto after = JsonLines(Ctl({"audit", "--after-seq", "3", "--limit", "2", "--format", "json"}).out);
  ASSERT_EQ(after.size(), 2u);
  EXPECT_EQ(after[0]["seq"], 4);
  EXPECT_EQ(after[1]["seq"], 5);

  EXPECT_EQ(JsonLines(Ctl({"audit", "--since", "1h", "--format", "json"}).out).size(), all.size());
  EXPECT_TRUE(JsonLines(Ctl({"audit", "--until", "1h", "--format", "json"}).out).empty());
  // A time copied from the output works as a filter: [since, until).
  const std::string at = v9[1]["at"];
  auto since = JsonLines(Ctl({"audit", "--since", at, "--vertex", "9", "--format", "json"}).out);
  ASSERT_EQ(since.size(), 1u);
  EXPECT_EQ(since[0]["kind"], "unblock");
  auto until = JsonLines(Ctl({"audit", "--until", at, "--vertex", "9", "--format", "json"}).out);
  ASSERT_EQ(until.size(), 1u);
  EXPECT_EQ(until[0]["kind"], "block");
}

TEST_F(AuditTest, AuditOffline_ReadsACopyAndAgreesWithTheServer) {
  MakeHistory();
  auto online = Ctl({"audit", "--format", "json"});
  ASSERT_CTL_OK(online);
  // While the server runs: a consistent copy, the same rows.
  auto live_copy = CtlBare({"audit", "--db", db(), "--format", "json"});
  ASSERT_CTL_OK(live_copy);
  EXPECT_EQ(live_copy.out, online.out);
  auto filtered = CtlBare({"audit", "--db", db(), "--vertex", "9", "--format", "csv"});
  ASSERT_CTL_OK(filtered);
  EXPECT_EQ(Lines(filtered.out).size(), 3u) << filtered.out;
  car_.reset();
  StopServer();
  auto offline = CtlBare({"audit", "--db", db(), "--kind", "grant", "--format", "json"});
  ASSERT_CTL_OK(offline);
  ASSERT_EQ(JsonLines(offline.out).size(), 1u);

  auto missing = CtlBare({"audit", "--db", dir_.File("nope.db")});
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("nope.db: no such database file"), std::string::npos) << missing.err;
}

TEST_F(AuditTest, AuditVerify_PassesOnTheServersLog) {
  MakeHistory();
  auto live = CtlBare({"audit", "verify", "--db", db(), "--format", "json"});
  ASSERT_CTL_OK(live);
  const auto v = JsonLines(live.out).at(0);
  EXPECT_EQ(v["verdict"], "ok");
  EXPECT_EQ(v["hash_chain"], "intact");
  EXPECT_EQ(v["replay"], "ok");
  EXPECT_EQ(v["holds_table"], "matches the replay");
  EXPECT_TRUE(v["first_bad_seq"].is_null());
  EXPECT_GE(v["rows"].get<int>(), 8);

  auto table = CtlBare({"audit", "verify", "--db", db()});
  ASSERT_CTL_OK(table);
  EXPECT_NE(table.out.find("verdict        ok\n"), std::string::npos) << table.out;
}

TEST_F(AuditTest, AuditVerify_FailsNamingTheRowAlteredByHand) {
  MakeHistory();
  car_.reset();
  StopServer();
  Sql("DROP TRIGGER audit_is_append_only_update; "
      "UPDATE audit SET detail = 'reason=nothing to see' WHERE seq = 4;");
  auto r = CtlBare({"audit", "verify", "--db", db(), "--format", "json"});
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  const auto v = JsonLines(r.out).at(0);
  EXPECT_EQ(v["verdict"], "BAD");
  EXPECT_EQ(v["first_bad_seq"], 4);
  EXPECT_NE(v["hash_chain"].get<std::string>().find("audit row 4: content does not match its hash"),
            std::string::npos)
      << v["hash_chain"];
  EXPECT_NE(r.err.find("audit log of " + db() + " is BAD: first bad row is seq 4"),
            std::string::npos)
      << r.err;
}

TEST_F(AuditTest, AuditVerify_CatchesAHoldsTableThatDisagreesWithTheLog) {
  MakeHistory();
  car_.reset();
  StopServer();
  Sql("DELETE FROM holds WHERE vertex_id = 3;");  // the block of 3 vanishes from the table only
  auto r = CtlBare({"audit", "verify", "--db", db()});
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_NE(r.err.find("the holds table disagrees with the log: vertex 3"), std::string::npos)
      << r.err;
}

TEST_F(AuditTest, AuditVerify_WithoutADatabaseSaysItIsOfflineOnly) {
  auto r = Ctl({"audit", "verify"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("audit verify works offline only"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--db FILE"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace valet::testing
