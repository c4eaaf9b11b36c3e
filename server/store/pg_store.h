// The PostgreSQL backend of Store, with the SQLite backend's guarantees:
// the holds table's primary key refuses a second holder, one transaction per
// group commit, the audit log append-only by triggers and hash-chained with
// the same canonical content (server/audit/audit_chain.h), migrations one
// transaction each with a newer schema refused. Prepared statements only.
// Not thread-safe: one thread (the ledger's writer) owns it.
//
// Fencing (several valet-server processes on one database): once SetFence
// is given the lease epoch this process holds (server/store/pg_lease.h),
// every Commit checks it inside its own transaction, holding the lease row
// with FOR SHARE, so a deposed active's late writes are refused by
// PostgreSQL (ABORTED) and a take-over waits for a commit in flight.
#ifndef VALET_SERVER_STORE_PG_STORE_H_
#define VALET_SERVER_STORE_PG_STORE_H_

#include <atomic>
#include <memory>
#include <span>
#include <string>

#include "server/audit/audit_source.h"
#include "server/store/pg_conn.h"
#include "server/store/pg_migrations.h"
#include "server/store/store.h"

namespace valet {

struct PgOptions {
  // on: a commit is answered once its WAL is flushed on the database server
  // (PostgreSQL's default). off: may lose the last commits if PostgreSQL crashes.
  bool synchronous_commit = true;
  // How long a write waits for a row or table lock another session holds
  // before UNAVAILABLE (SQLite's busy timeout).
  int lock_timeout_ms = 2000;
};

class PgStore final : public Store {
 public:
  // Connects to `uri` and migrates the database with `migrations`.
  static Result<std::unique_ptr<PgStore>> Open(
      const std::string& uri, const PgOptions& options = {},
      std::span<const Migration> migrations = BundledPgMigrations());

  Result<LedgerImage> Load() override;
  // UNAVAILABLE while the database is unreachable (reconnects on the next
  // call); ABORTED when fenced: another process holds the lease now.
  Status Commit(std::span<const Change> changes) override;

  // 0: no check (one server on the database). Any other value: the lease
  // epoch every later commit must still find in the database.
  void SetFence(Epoch epoch) { fence_.store(epoch); }

 private:
  explicit PgStore(pg::Connection db) : db_(std::move(db)) {}
  Status EnsureConnected();
  Status ApplyOne(const Change& change);
  Status ApplyManager(const ManagerChange& change);
  Status LoadImage(LedgerImage& image);
  Status Run(const std::string& name, std::initializer_list<pg::Param> params,
             std::int64_t* affected = nullptr);

  pg::Connection db_;
  std::atomic<Epoch> fence_{0};
};

class PgAuditSource final : public AuditSource {
 public:
  // Its own connection; the database must have been migrated.
  static Result<std::unique_ptr<PgAuditSource>> Open(const std::string& uri);
  Status ReadAudit(const AuditQuery& query,
                   const std::function<bool(const AuditRecord&)>& sink) override;
  Result<std::vector<HoldRecord>> ReadHolds() override;
  // One REPEATABLE READ, READ ONLY transaction: every read in it sees the
  // snapshot of its first statement; the writer is not held up.
  Status ReadConsistently(const std::function<Status()>& reads) override;

 private:
  explicit PgAuditSource(pg::Connection db) : db_(std::move(db)) {}
  pg::Connection db_;
};

}  // namespace valet

#endif  // VALET_SERVER_STORE_PG_STORE_H_
