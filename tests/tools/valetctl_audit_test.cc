// valetctl audit against a live server and offline on a copy of its
// database, and audit verify (live through Admin.VerifyAudit, and offline)
// on an intact log, on one altered by hand, and while cars drive.
#include <sqlite3.h>

#include <atomic>
#include <thread>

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
  EXPECT_EQ(lines.at(0), "seq,at,kind,car,vertex,grant,request,path,detail,prev_hash,hash");
  EXPECT_EQ(lines.size(), rows.size() + 1);

  auto table = Ctl({"audit"});
  ASSERT_CTL_OK(table);
  const auto t = Lines(table.out);
  EXPECT_EQ(t.at(0).rfind("SEQ  AT ", 0), 0u) << t.at(0);
  EXPECT_NE(t.at(0).find("KIND"), std::string::npos);
  EXPECT_NE(t.at(0).find("PATH"), std::string::npos);
  EXPECT_EQ(t.at(0).find("HASH"), std::string::npos) << "hashes are for machines";
  EXPECT_EQ(t.size(), rows.size() + 1);
}

TEST_F(AuditTest, Audit_FiltersByCarVertexKindSeqLimitAndTime) {
  MakeHistory();
  auto all = JsonLines(Ctl({"audit", "--format", "json"}).out);
  ASSERT_FALSE(all.empty());

  auto grants = JsonLines(Ctl({"audit", "--car", "car-1", "--kind", "grant", "--format", "json"}).out);
  ASSERT_EQ(grants.size(), 1u);
  EXPECT_EQ(grants[0]["detail"], "claims=none");
  EXPECT_EQ(grants[0]["path"], nlohmann::json::parse("[5,6,10,13]"));

  auto v9 = JsonLines(Ctl({"audit", "--vertex", "9", "--format", "json"}).out);
  ASSERT_EQ(v9.size(), 2u);
  EXPECT_EQ(v9[0]["kind"], "block");
  EXPECT_EQ(v9[1]["kind"], "unblock");

  auto after = JsonLines(Ctl({"audit", "--after-seq", "3", "--limit", "2", "--format", "json"}).out);
  ASSERT_EQ(after.size(), 2u);
  EXPECT_EQ(after[0]["seq"], 4);
  EXPECT_EQ(after[1]["seq"], 5);

  // Every row of the last hour; the log may have grown since `all` was read
  // (the server audits car events as they come), so compare its prefix.
  auto hour = JsonLines(Ctl({"audit", "--since", "1h", "--format", "json"}).out);
  ASSERT_GE(hour.size(), all.size());
  for (std::size_t i = 0; i < all.size(); ++i) EXPECT_EQ(hour[i]["seq"], all[i]["seq"]);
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

// Traffic on the live server: car-9 shuttles 15 <-> 16 through 11 (reserve,
// then arrive and release vertex by vertex) until told to stop.
class Shuttle {
 public:
  explicit Shuttle(const std::string& address) {
    thread_ = std::thread([this, address] {
      TestCar car(address, "car-9");
      if (!car.Open(15).ok()) return;
      std::int32_t at = 15;
      while (!stop_.load()) {
        const std::int32_t to = at == 15 ? 16 : 15;
        v1::ReservePathReply reply;
        if (!car.Reserve({at, 11, to}, &reply).ok() || !car.Arrive(11).ok() ||
            !car.Release(at).ok() || !car.Arrive(to).ok() || !car.Release(11).ok()) {
          failed_ = true;
          return;
        }
        at = to;
        ++trips_;
      }
    });
  }
  ~Shuttle() { Stop(); }
  void Stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  int trips() const { return trips_.load(); }
  bool failed() const { return failed_.load(); }

 private:
  std::atomic<bool> stop_{false};
  std::atomic<bool> failed_{false};
  std::atomic<int> trips_{0};
  std::thread thread_;
};

TEST_F(AuditTest, AuditVerifyLive_PassesWhileCarsDriveAndAgreesWithOffline) {
  MakeHistory();
  Shuttle shuttle(address_);
  // Each check reads the log and the holds table as one commit while the
  // shuttle's grants and releases keep committing.
  std::int64_t last_rows = 0;
  for (int i = 0; i < 8; ++i) {
    auto r = Ctl({"audit", "verify", "--format", "json"});
    ASSERT_CTL_OK(r);
    const auto v = JsonLines(r.out).at(0);
    EXPECT_EQ(v["verdict"], "ok") << r.out;
    EXPECT_EQ(v["hash_chain"], "intact");
    EXPECT_EQ(v["replay"], "ok");
    EXPECT_EQ(v["holds_table"], "matches the replay");
    EXPECT_TRUE(v["first_bad_seq"].is_null());
    EXPECT_EQ(v["database"], "valet-server at " + address_);
    EXPECT_GE(v["rows"].get<std::int64_t>(), last_rows);
    last_rows = v["rows"].get<std::int64_t>();
  }
  shuttle.Stop();
  ASSERT_FALSE(shuttle.failed());
  EXPECT_GE(shuttle.trips(), 1) << "the checks ran with traffic";

  // Quiet now: live and offline count the same rows and print the same lines.
  auto live = Ctl({"audit", "verify"});
  ASSERT_CTL_OK(live);
  auto offline = CtlBare({"audit", "verify", "--db", db()});
  ASSERT_CTL_OK(offline);
  auto without_first = [](const std::string& table) {
    return table.substr(table.find('\n') + 1);  // the first line names what was checked
  };
  EXPECT_EQ(without_first(live.out), without_first(offline.out)) << live.out << offline.out;
  EXPECT_NE(live.out.find("verdict        ok\n"), std::string::npos) << live.out;
}

TEST_F(AuditTest, AuditVerifyLive_FailsNamingTheRowAlteredByHand) {
  MakeHistory();
  car_.reset();
  StopServer();
  Sql("DROP TRIGGER audit_is_append_only_update; "
      "UPDATE audit SET detail = 'reason=nothing to see' WHERE seq = 4;");
  StartServer();
  auto r = Ctl({"audit", "verify", "--format", "json"});
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  const auto v = JsonLines(r.out).at(0);
  EXPECT_EQ(v["verdict"], "BAD");
  EXPECT_EQ(v["first_bad_seq"], 4);
  EXPECT_NE(v["hash_chain"].get<std::string>().find("audit row 4: content does not match its hash"),
            std::string::npos)
      << v["hash_chain"];
  EXPECT_NE(r.err.find("audit log of valet-server at " + address_ +
                       " is BAD: first bad row is seq 4"),
            std::string::npos)
      << r.err;
}

TEST_F(AuditTest, AuditVerifyLive_AnUnreachableServerExits3) {
  auto r = CtlBare({"--server", "127.0.0.1:1", "audit", "verify"});
  EXPECT_EQ(r.exit_code, 3) << r.out << r.err;
}

}  // namespace
}  // namespace valet::testing
