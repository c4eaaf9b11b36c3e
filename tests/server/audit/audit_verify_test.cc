// VerifyAudit against a log the ledger wrote on the paper's lot: an honest
// log passes (TearDown), and a row altered by hand is named.
#include "server/audit/audit_replay.h"

#include <gtest/gtest.h>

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
    ASSERT_TRUE(db->Exec("UPDATE audit SET detail = 'path=1,6,2' WHERE seq = 3").ok());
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
  ASSERT_TRUE(db->Exec("UPDATE audit SET detail = 'path=1,6,5' WHERE seq = 3").ok());
}

}  // namespace
}  // namespace valet
