// A Txn's Change is applied by the store as erases, then updates, then
// inserts. Whatever one transaction does to one vertex (granted and cut in
// one Settle, handed over and cut), the Change it hands the store must come
// out to the same holds as its in-memory state — checked here on a real
// SQLite store.
#include "server/ledger/txn.h"

#include <gtest/gtest.h>

#include <map>
#include <memory>
#include <vector>

#include "server/store/sqlite_store.h"
#include "tests/support/temp_dir.h"

namespace valet {
namespace {

HoldRecord Hold(VertexId v, const std::string& car, HoldKind kind) {
  return HoldRecord{v, car, kind, std::nullopt, 1};
}

class TxnTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto store = SqliteStore::Open(dir_.File("txn.db"));
    ASSERT_TRUE(store.ok()) << store.status().ToString();
    store_ = std::move(store).value();
    // Vertex 5 is stored, held by car-a.
    Txn first(state_, 0);
    first.InsertHold(Hold(5, "car-a", HoldKind::kOccupied));
    const std::vector<Change> changes{first.change()};
    ASSERT_TRUE(store_->Commit(changes).ok());
  }
  // Commits `txn` and checks the stored holds equal the in-memory ones.
  void CommitAndCompare(const Txn& txn) {
    const std::vector<Change> changes{txn.change()};
    Status committed = store_->Commit(changes);
    ASSERT_TRUE(committed.ok()) << committed.ToString();
    auto image = store_->Load();
    ASSERT_TRUE(image.ok());
    std::map<VertexId, std::pair<std::string, HoldKind>> stored, memory;
    for (const HoldRecord& h : image->holds) stored[h.vertex_id] = {h.holder, h.kind};
    for (const auto& [v, h] : state_.holds) memory[v] = {h.holder, h.kind};
    EXPECT_EQ(stored, memory);
  }

  testing::TempDir dir_;
  std::unique_ptr<SqliteStore> store_;
  LedgerState state_;
};

TEST_F(TxnTest, AHoldInsertedAndErasedInOneTransactionIsNeverStored) {
  Txn txn(state_, 0);
  txn.InsertHold(Hold(6, "car-b", HoldKind::kReserved));  // granted ...
  txn.EraseHold(6);                                        // ... and cut
  EXPECT_TRUE(txn.change().insert_holds.empty());
  EXPECT_TRUE(txn.change().erase_holds.empty());
  CommitAndCompare(txn);
}

TEST_F(TxnTest, AStoredHoldUpdatedThenErasedIsErased) {
  Txn txn(state_, 0);
  HoldRecord kept = Hold(5, "car-a", HoldKind::kReserved);
  txn.UpdateHold(kept);
  txn.EraseHold(5);
  EXPECT_TRUE(txn.change().update_holds.empty());
  CommitAndCompare(txn);
}

TEST_F(TxnTest, AHoldInsertedThenUpdatedIsInsertedAsUpdated) {
  Txn txn(state_, 0);
  txn.InsertHold(Hold(6, "car-b", HoldKind::kReserved));
  txn.UpdateHold(Hold(6, "car-b", HoldKind::kOccupied));
  EXPECT_TRUE(txn.change().update_holds.empty());
  CommitAndCompare(txn);
  EXPECT_EQ(state_.holds.at(6).kind, HoldKind::kOccupied);
}

TEST_F(TxnTest, AStoredHoldFreedHandedOverAndCutInOneTransaction) {
  Txn txn(state_, 0);
  txn.EraseHold(5);                                        // car-a left it
  txn.InsertHold(Hold(5, "car-b", HoldKind::kReserved));  // handed to car-b
  txn.EraseHold(5);                                        // car-b cut before it
  CommitAndCompare(txn);
  EXPECT_EQ(state_.holds.count(5), 0u);
}

}  // namespace
}  // namespace valet
