// What the SQLite audit source's indexes buy: a query by car or by vertex on
// a long log visits the buckets and its own rows, not the log.
#include <gtest/gtest.h>

#include <limits>

#include "server/store/sqlite_store.h"
#include "tests/server/store/audit_seqs.h"
#include "tests/support/temp_dir.h"

namespace valet {
namespace {

AuditRecord Row(AuditSeq seq, std::string car, std::optional<VertexId> vertex) {
  AuditRecord a;
  a.seq = seq;
  a.at_ms = 1000 + seq;
  a.kind = AuditKind::kArrive;
  a.car_id = std::move(car);
  a.vertex_id = vertex;
  a.prev_hash = "p";
  a.hash = "h";
  return a;
}

class SqliteAuditSourceTest : public ::testing::Test {
 protected:
  static constexpr AuditSeq kRows = 20000;
  // car-2 at vertex 9 has three rows in a log of 20,000; car-1 at vertex 1
  // has the rest.
  void SetUp() override {
    auto store = SqliteStore::Open(path_);
    ASSERT_TRUE(store.ok()) << store.status().ToString();
    Change c;
    for (AuditSeq seq = 1; seq <= kRows; ++seq) {
      const bool rare = seq == 300 || seq == 9000 || seq == 19999;
      c.audit.push_back(rare ? Row(seq, "car-2", 9) : Row(seq, "car-1", 1));
    }
    ASSERT_TRUE((*store)->Commit({&c, 1}).ok());
    auto source = SqliteAuditSource::Open(path_);
    ASSERT_TRUE(source.ok()) << source.status().ToString();
    source_ = std::move(source).value();
  }

  std::vector<AuditSeq> Read(const AuditQuery& q) { return testing::AuditSeqs(*source_, q); }

  testing::TempDir dir_;
  std::string path_ = dir_.File("audit.db");
  std::unique_ptr<SqliteAuditSource> source_;
};

TEST_F(SqliteAuditSourceTest, AQueryByCarVisitsFarFewerStepsThanTheLogHasRows) {
  AuditQuery q;
  q.car_id = "car-2";
  EXPECT_EQ(Read(q), (std::vector<AuditSeq>{300, 9000, 19999}));
  // A scan of the log takes several steps per row; one seek per bucket of
  // 256 takes a few dozen per bucket.
  EXPECT_LT(source_->ReadSteps(), kRows) << "the query scanned the log";
}

// The RPC edge refuses a negative after_seq; a local reader (valetctl --db)
// passing one gets the whole log, not a seek for every bucket below zero.
TEST_F(SqliteAuditSourceTest, ANegativeStartReadsFromTheFirstRow) {
  AuditQuery q;
  q.car_id = "car-2";
  q.after_seq = std::numeric_limits<AuditSeq>::min() / 2;
  EXPECT_EQ(Read(q), (std::vector<AuditSeq>{300, 9000, 19999}));
  EXPECT_LT(source_->ReadSteps(), kRows);
}

TEST_F(SqliteAuditSourceTest, AQueryByVertexVisitsFarFewerStepsThanTheLogHasRows) {
  AuditQuery q;
  q.vertex_id = 9;
  q.after_seq = 300;
  EXPECT_EQ(Read(q), (std::vector<AuditSeq>{9000, 19999}));
  EXPECT_LT(source_->ReadSteps(), kRows) << "the query scanned the log";
}

TEST_F(SqliteAuditSourceTest, AQueryByKindWalksItsIndexNotTheLog) {
  AuditQuery q;
  q.kind = AuditKind::kBlock;  // no row has it
  EXPECT_TRUE(Read(q).empty());
  EXPECT_LT(source_->ReadSteps(), 100) << "the query scanned the log";
}

}  // namespace
}  // namespace valet
