// The WAL is copied back by the store's checkpointer thread, not by the
// commits: it stays bounded however many commits the writer makes, and the
// database file receives the pages.
#include "server/store/wal_checkpointer.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "server/store/sqlite_store.h"
#include "tests/support/temp_dir.h"

namespace valet {
namespace {

AuditRecord Row(AuditSeq seq) {
  AuditRecord a;
  a.seq = seq;
  a.at_ms = 1000 + seq;
  a.kind = AuditKind::kShutdown;
  a.car_id = "car-" + std::to_string(seq % 97);
  a.vertex_id = static_cast<VertexId>(seq % 31);
  a.detail = "a row of some length, like the ledger's, to fill pages";
  a.prev_hash = std::string(64, 'a');
  a.hash = std::string(64, 'b');
  return a;
}

std::uintmax_t SizeOf(const std::string& file) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(file, ec);
  return ec ? 0 : size;
}

// Without a checkpoint the WAL of these commits grows past 30,000 pages;
// SQLite's own automatic checkpoint is off for this connection, and the
// writer, which never pauses here, checkpoints itself at 8,000 pages.
TEST(WalCheckpointer, KeepsTheWalBoundedWhileTheWriterCommits) {
  testing::TempDir dir;
  const std::string db = dir.File("wal.db");
  SqliteOptions options;
  options.synchronous = SqliteOptions::Sync::kNormal;  // the disk's speed is not the point
  auto store = SqliteStore::Open(db, options);
  ASSERT_TRUE(store.ok()) << store.status().ToString();
  const std::uintmax_t db_before = SizeOf(db);
  std::uintmax_t wal_most = 0;
  constexpr int kCommits = 10000;
  for (AuditSeq seq = 1; seq <= kCommits; ++seq) {
    Change c;
    c.audit.push_back(Row(seq));
    ASSERT_TRUE((*store)->Commit({&c, 1}).ok()) << "commit " << seq;
    wal_most = std::max(wal_most, SizeOf(db + "-wal"));
  }
  // Bounded: past the writer's threshold by the commit that crossed it,
  // however late a loaded machine runs the checkpointer thread. (Under load
  // the thread's back-to-back passes once kept the writer's checkpoint BUSY
  // on every commit, and the WAL grew past 60 MB here.) A frame is a page
  // and its 24-byte header, after the WAL's 32-byte header.
  constexpr std::uintmax_t kFrame = 4096 + 24;
  constexpr std::uintmax_t kMostFrames = WalCheckpointer::kInlineFactor * 1000 + 100;
  EXPECT_LT(wal_most, 32 + kMostFrames * kFrame)
      << "the WAL grew to " << wal_most << " bytes, " << (wal_most - 32) / kFrame << " frames";
  EXPECT_GT(SizeOf(db), db_before + 100 * 4096) << "no page reached the database file";
  store->reset();
  // Everything committed is there, after the last connection closed.
  auto reopened = SqliteStore::Open(db, options);
  ASSERT_TRUE(reopened.ok());
  auto image = (*reopened)->Load();
  ASSERT_TRUE(image.ok());
  ASSERT_TRUE(image->last_audit.has_value());
  EXPECT_EQ(image->last_audit->seq, kCommits);
}

}  // namespace
}  // namespace valet
