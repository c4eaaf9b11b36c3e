// The hash chain on its own, over rows held in memory: no store, no ledger.
#include "server/audit/audit_chain.h"

#include <gtest/gtest.h>

#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "server/audit/audit_source.h"
#include "server/domain/audit_kind.h"

namespace valet {
namespace {

// A log in memory; ReadAudit ignores the query (the chain reads it whole).
class RowsSource final : public AuditSource {
 public:
  explicit RowsSource(std::vector<AuditRecord> rows) : rows_(std::move(rows)) {}
  Status ReadAudit(const AuditQuery&,
                   const std::function<bool(const AuditRecord&)>& sink) override {
    for (const auto& row : rows_) {
      if (!sink(row)) break;
    }
    return Status::Ok();
  }
  Result<std::vector<HoldRecord>> ReadHolds() override { return std::vector<HoldRecord>{}; }

 private:
  std::vector<AuditRecord> rows_;
};

AuditRecord Row(AuditSeq seq, std::string kind, std::string detail) {
  AuditRecord row;
  row.seq = seq;
  row.at_ms = 10 + seq;
  row.kind = ParseAuditKind(kind).value();  // throws (fails the test) on a typo
  row.car_id = "car-a";
  row.detail = std::move(detail);
  return row;
}

// Three rows chained as the ledger chains them.
std::vector<AuditRecord> ChainedRows() {
  std::vector<AuditRecord> rows = {Row(1, "enter", ""), Row(2, "request", "wait=1"),
                                   Row(3, "grant", "")};
  rows[1].path = {1, 6, 5};
  rows[2].path = {1, 6, 5};
  rows[0].vertex_id = 1;
  rows[1].request_id = 1;
  rows[2].grant_id = 1;
  rows[2].request_id = 1;
  std::string prev = GenesisHash();
  for (auto& row : rows) {
    row.prev_hash = prev;
    row.hash = ChainHash(prev, row);
    prev = row.hash;
  }
  return rows;
}

std::optional<ChainBreak> Verify(std::vector<AuditRecord> rows) {
  RowsSource source(std::move(rows));
  auto verdict = VerifyAuditChain(source);
  EXPECT_TRUE(verdict.ok()) << verdict.status().ToString();
  return verdict.ok() ? *verdict : std::nullopt;
}

TEST(AuditChain, AnHonestLogVerifies) { EXPECT_FALSE(Verify(ChainedRows())); }

TEST(AuditChain, CanonicalContentTellsFieldsApart) {
  // Length-prefixed fields: moving text from one field to the next changes it.
  AuditRecord a = Row(1, "grant", "x");
  a.path = {1, 6};
  const AuditRecord b = Row(1, "grant", "x3:1,6;");  // a detail posing as a path
  EXPECT_NE(CanonicalContent(a), CanonicalContent(b));
  AuditRecord no_car = Row(1, "grant", "");
  no_car.car_id = std::nullopt;
  AuditRecord empty_car = Row(1, "grant", "");
  empty_car.car_id = "";
  EXPECT_NE(CanonicalContent(no_car), CanonicalContent(empty_car));
}

TEST(AuditChain, ARowWithoutAPathHashesAsBeforeThePathColumn) {
  // Rows written before migration 0006 said their path in detail and have
  // no path: their content, and so every stored hash, must not change.
  // The expected text is the version-1 format written out by hand, and its
  // hash was taken with sha256sum, not with this code.
  AuditRecord old = Row(3, "grant", "path=1,6,5");
  old.vertex_id = 5;
  old.grant_id = 1;
  EXPECT_EQ(CanonicalContent(old),
            "valet-audit-v1;1:3;2:13;5:grant;5:car-a;1:5;1:1;-;10:path=1,6,5;");
  EXPECT_EQ(ChainHash(GenesisHash(), old),
            "33a696a76e9be363ddaf341ba0ee14c28b8c1d6e50705c5d77fe2ff1d1874d3c");
  AuditRecord now = old;
  now.detail = "";
  now.path = {1, 6, 5};
  EXPECT_EQ(CanonicalContent(now), "valet-audit-v1;1:3;2:13;5:grant;5:car-a;1:5;1:1;-;0:;5:1,6,5;");
}

TEST(AuditChain, AnAlteredPathIsNamed) {
  auto rows = ChainedRows();
  rows[2].path = {1, 6, 2};
  auto broken = Verify(rows);
  ASSERT_TRUE(broken);
  EXPECT_EQ(broken->seq, 3);
  EXPECT_EQ(broken->reason, "audit row 3: content does not match its hash (row was altered)");
}

TEST(AuditChain, AnAlteredRowIsNamed) {
  auto rows = ChainedRows();
  rows[1].detail = "wait=0";
  auto broken = Verify(rows);
  ASSERT_TRUE(broken);
  EXPECT_EQ(broken->seq, 2);
  EXPECT_EQ(broken->reason, "audit row 2: content does not match its hash (row was altered)");
}

TEST(AuditChain, AMissingRowIsNamed) {
  auto rows = ChainedRows();
  rows.erase(rows.begin() + 1);
  auto broken = Verify(rows);
  ASSERT_TRUE(broken);
  EXPECT_EQ(broken->seq, 3);
  EXPECT_EQ(broken->reason, "audit row 3: expected seq 2 (rows missing or reordered)");
}

TEST(AuditChain, ARowRehashedWithoutItsPredecessorIsNamed) {
  // Rewriting a row and its own hash still breaks the link from the next row.
  auto rows = ChainedRows();
  rows[1].detail = "wait=0";
  rows[1].hash = ChainHash(rows[1].prev_hash, rows[1]);
  auto broken = Verify(rows);
  ASSERT_TRUE(broken);
  EXPECT_EQ(broken->seq, 3);
  EXPECT_EQ(broken->reason, "audit row 3: prev_hash does not match the hash of row 2");
}

}  // namespace
}  // namespace valet
