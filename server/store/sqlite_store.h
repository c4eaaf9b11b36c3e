// The SQLite backend of Store: WAL journal, synchronous=FULL unless told
// otherwise, foreign keys on, prepared statements only, BEGIN IMMEDIATE for
// every write. Not thread-safe: one thread (the ledger's writer) owns it.
#ifndef VALET_SERVER_STORE_SQLITE_STORE_H_
#define VALET_SERVER_STORE_SQLITE_STORE_H_

#include <memory>
#include <span>
#include <string>

#include "server/audit/audit_source.h"
#include "server/store/migrations.h"
#include "server/store/sqlite_db.h"
#include "server/store/store.h"
#include "server/store/wal_checkpointer.h"

namespace valet {

struct SqliteOptions {
  // FULL: a commit survives power loss. NORMAL: survives a process crash
  // (kill -9) but may lose the last commits on power loss.
  enum class Sync { kFull, kNormal } synchronous = Sync::kFull;
  int busy_timeout_ms = 2000;
  std::string vfs;  // a registered SQLite VFS; empty: the default (fault injection in tests)
  // Background: the WAL is copied back on a thread of its own
  // (wal_checkpointer.h), never inside a commit. Inline: SQLite's own
  // automatic checkpoint, in the commit that crosses 1,000 pages — for the
  // fault-injection tests, whose write counts must come from commits alone.
  enum class Checkpoint { kBackground, kInline } checkpoint = Checkpoint::kBackground;
};

class SqliteStore final : public Store {
 public:
  // Opens or creates `path` and migrates it with `migrations`
  // (default: everything in migrations/).
  static Result<std::unique_ptr<SqliteStore>> Open(
      const std::string& path, const SqliteOptions& options = {},
      std::span<const Migration> migrations = BundledMigrations());
  ~SqliteStore() override;

  Result<LedgerImage> Load() override;
  Status Commit(std::span<const Change> changes) override;

  // "ok", or SQLite's first complaint.
  Result<std::string> IntegrityCheck();

  // Rows the write statements have stepped through in whole-table scans
  // since Open. Every write is meant to go by key: tests hold this at 0.
  int FullScanSteps() const;

 private:
  struct Statements;
  SqliteStore(sqlite::Db db, std::unique_ptr<Statements> statements,
              std::unique_ptr<WalCheckpointer> checkpointer);
  Status ApplyOne(const Change& change);
  Status ApplyManager(const ManagerChange& change);
  Status LoadManager(ManagerImage& image);

  sqlite::Db db_;
  std::unique_ptr<Statements> stmts_;
  std::unique_ptr<WalCheckpointer> checkpointer_;  // null: SQLite checkpoints inline
};

class SqliteAuditSource final : public AuditSource {
 public:
  // A read-only connection; the database must exist and be migrated.
  static Result<std::unique_ptr<SqliteAuditSource>> Open(const std::string& path,
                                                          int busy_timeout_ms = 2000);
  Status ReadAudit(const AuditQuery& query,
                   const std::function<bool(const AuditRecord&)>& sink) override;
  Result<std::vector<HoldRecord>> ReadHolds() override;
  // One read transaction (BEGIN ... ROLLBACK): with WAL, every read in it sees
  // the snapshot taken at its first read; the writer is not held up.
  Status ReadConsistently(const std::function<Status()>& reads) override;

  // SQLite's virtual-machine steps over every ReadAudit so far: about
  // proportional to the rows and index entries visited. Tests hold a query
  // by car on a long log to far fewer steps than the log has rows.
  std::int64_t ReadSteps() const { return steps_; }

 private:
  explicit SqliteAuditSource(sqlite::Db db) : db_(std::move(db)) {}
  sqlite::Db db_;
  std::int64_t steps_ = 0;
};

}  // namespace valet

#endif  // VALET_SERVER_STORE_SQLITE_STORE_H_
