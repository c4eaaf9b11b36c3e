// VerifyAudit against a log the ledger wrote on the paper's lot: an honest
// log passes (TearDown), and a row altered by hand is named.
#include <gtest/gtest.h>

#include "server/audit/audit_chain.h"
#include "server/audit/audit_replay.h"
#include "server/store/sqlite_db.h"
#include "server/store/sqlite_store.h"
#include "tests/server/ledger/ledger_fixture.h"

namespace valet {
namespace {

class AuditVerifyTest : public ::testing::Test, protected testing::LedgerFixture {
 protected:
  AuditVerifyTest() : LedgerFixture("seed-16", 64, "", /*pipelining=*/false) {}
  void TearDown() override {
    Close();
    ExpectAuditConsistent();
  }
};

TEST_F(AuditVerifyTest, TamperedAuditRowIsNamedByVerification) {
  auto entered = ledger().Attach("car-a", 1);
  ASSERT_TRUE(entered.ok()) << entered.status().ToString();
  auto reserved = ledger().Reserve({"car-a", entered->epoch, {1, 6, 5}, /*wait=*/false});
  ASSERT_TRUE(reserved.ok()) << reserved.status().ToString();
  Close();
  {
    auto db = sqlite::Db::Open(db_path(), 1000);
    ASSERT_TRUE(db->Exec("DROP TRIGGER audit_is_append_only_update").ok());
    ASSERT_TRUE(db->Exec("UPDATE audit SET path = '1,6,2' WHERE seq = 3").ok());
  }
  auto source = SqliteAuditSource::Open(db_path());
  auto verdict = VerifyAudit(**source);
  ASSERT_TRUE(verdict.ok());
  ASSERT_TRUE(verdict->chain_break);
  EXPECT_EQ(*verdict->chain_break,
            "audit row 3: content does not match its hash (row was altered)");
  EXPECT_FALSE(verdict->holds_mismatch.empty());  // replay now disagrees with the table
  // Restore so TearDown's consistency check applies to an honest log.
  auto db = sqlite::Db::Open(db_path(), 1000);
  ASSERT_TRUE(db->Exec("UPDATE audit SET path = '1,6,5' WHERE seq = 3").ok());
}

// A log written before the path column (schema version 5): each row said its
// path in detail and its hash covered no path. Upgraded, it verifies as it
// did, the replay reads the old paths, and the log grows on in the new form.
TEST_F(AuditVerifyTest, ALogFromBeforeThePathColumnVerifiesAndGrowsOn) {
  auto entered = ledger().Attach("car-a", 1);
  ASSERT_TRUE(entered.ok()) << entered.status().ToString();
  ASSERT_TRUE(ledger().Reserve({"car-a", entered->epoch, {1, 6, 5}, /*wait=*/false}).ok());
  Close();
  {
    // Turn the file into what version 5 wrote: "path=" in front of the
    // detail, no path column, the chain hashed over those rows, and its
    // indexes.
    std::vector<AuditRecord> rows;
    {
      auto source = SqliteAuditSource::Open(db_path());
      ASSERT_TRUE(source.ok());
      ASSERT_TRUE((*source)
                      ->ReadAudit({},
                                  [&](const AuditRecord& r) {
                                    rows.push_back(r);
                                    return true;
                                  })
                      .ok());
    }
    auto db = sqlite::Db::Open(db_path(), 1000);
    ASSERT_TRUE(db.ok());
    std::string append_only;  // the trigger refusing UPDATE, put back afterwards
    {
      auto t = db->Prepare("SELECT sql FROM sqlite_master WHERE name = 'audit_is_append_only_update'");
      ASSERT_TRUE(*t->Step());
      append_only = t->ColumnText(0);
    }
    ASSERT_TRUE(db->Exec("DROP TRIGGER audit_is_append_only_update").ok());
    std::string prev = GenesisHash();
    int legacy = 0;
    for (AuditRecord& r : rows) {
      if (!r.path.empty()) {
        r.detail = "path=" + FormatPath(r.path) + (r.detail.empty() ? "" : " " + r.detail);
        r.path.clear();
        ++legacy;
      }
      r.prev_hash = prev;
      r.hash = ChainHash(prev, r);
      prev = r.hash;
      auto u =
          db->Prepare("UPDATE audit SET detail = ?1, prev_hash = ?2, hash = ?3 WHERE seq = ?4");
      u->Bind(1, std::string_view(r.detail))
          .Bind(2, std::string_view(r.prev_hash))
          .Bind(3, std::string_view(r.hash))
          .Bind(4, r.seq);
      ASSERT_TRUE(u->Run().ok());
    }
    ASSERT_EQ(legacy, 2);  // the request and the grant
    ASSERT_TRUE(db->Exec("ALTER TABLE audit DROP COLUMN path").ok());
    // Version 5's by-car and by-vertex indexes, which version 7 replaces.
    ASSERT_TRUE(db->Exec("DROP INDEX audit_by_car_bucket; DROP INDEX audit_by_vertex_bucket; "
                         "CREATE INDEX audit_by_car ON audit(car_id, seq); "
                         "CREATE INDEX audit_by_vertex ON audit(vertex_id, seq)")
                    .ok());
    ASSERT_TRUE(db->Exec(append_only).ok());
    ASSERT_TRUE(db->Exec("PRAGMA user_version = 5").ok());
  }
  Reopen();  // migrates to the newest version
  auto b = ledger().Attach("car-b", 9);
  ASSERT_TRUE(b.ok()) << b.status().ToString();
  ASSERT_TRUE(ledger().Reserve({"car-b", b->epoch, {9, 10, 13}, /*wait=*/false}).ok());
  Close();
  std::vector<AuditRecord> grants;
  auto source = SqliteAuditSource::Open(db_path());
  ASSERT_TRUE(source.ok());
  AuditQuery q;
  q.kind = AuditKind::kGrant;
  ASSERT_TRUE((*source)
                  ->ReadAudit(q,
                              [&](const AuditRecord& r) {
                                grants.push_back(r);
                                return true;
                              })
                  .ok());
  ASSERT_EQ(grants.size(), 2u);
  EXPECT_EQ(grants[0].detail, "path=1,6,5");  // as version 5 wrote it
  EXPECT_TRUE(grants[0].path.empty());
  EXPECT_EQ(grants[1].detail, "");
  EXPECT_EQ(grants[1].path, (std::vector<VertexId>{9, 10, 13}));
  // TearDown: the chain across both forms, the replay and the holds agree.
}

}  // namespace
}  // namespace valet
