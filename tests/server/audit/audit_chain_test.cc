// The hash chain on its own, over rows held in memory: no store, no ledger.
#include "server/audit/audit_chain.h"

#include <gtest/gtest.h>

#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "server/audit/audit_source.h"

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
  row.kind = std::move(kind);
  row.car_id = "car-a";
  row.detail = std::move(detail);
  return row;
}

// Three rows chained as the ledger chains them.
std::vector<AuditRecord> ChainedRows() {
  std::vector<AuditRecord> rows = {Row(1, "attach", ""), Row(2, "request", "path=1,6,5"),
                                   Row(3, "grant", "path=1,6,5")};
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
  const AuditRecord a = Row(1, "grant", "x");
  const AuditRecord b = Row(1, "gran", "tx");
  EXPECT_NE(CanonicalContent(a), CanonicalContent(b));
  AuditRecord no_car = Row(1, "grant", "");
  no_car.car_id = std::nullopt;
  AuditRecord empty_car = Row(1, "grant", "");
  empty_car.car_id = "";
  EXPECT_NE(CanonicalContent(no_car), CanonicalContent(empty_car));
}

TEST(AuditChain, AnAlteredRowIsNamed) {
  auto rows = ChainedRows();
  rows[1].detail = "path=1,6,2";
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
  rows[1].detail = "path=1,6,2";
  rows[1].hash = ChainHash(rows[1].prev_hash, rows[1]);
  auto broken = Verify(rows);
  ASSERT_TRUE(broken);
  EXPECT_EQ(broken->seq, 3);
  EXPECT_EQ(broken->reason, "audit row 3: prev_hash does not match the hash of row 2");
}

}  // namespace
}  // namespace valet
