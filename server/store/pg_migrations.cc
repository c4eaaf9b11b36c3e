#include "server/store/pg_migrations.h"

#include <string>

namespace valet {
namespace {

// pg_advisory_xact_lock's key for "migrating this database": any constant
// no other tool uses; "valet" in ASCII.
constexpr std::string_view kMigrationLock = "SELECT pg_advisory_xact_lock(495873467764)";

// Runs `body` in one transaction; rolls back on any failure.
template <typename Body>
Status InTransaction(pg::Connection& db, Body body) {
  VALET_RETURN_IF_ERROR(db.Exec("BEGIN"));
  Status s = body();
  if (s.ok()) s = db.Exec("COMMIT");
  if (!s.ok()) (void)db.Exec("ROLLBACK");
  return s;
}

Result<std::int64_t> LockedVersion(pg::Connection& db) {
  VALET_RETURN_IF_ERROR(db.Exec(kMigrationLock));
  VALET_RETURN_IF_ERROR(db.Exec(
      "CREATE TABLE IF NOT EXISTS valet_schema ("
      "  id INTEGER PRIMARY KEY CHECK (id = 1),"
      "  version INTEGER NOT NULL)"));
  VALET_ASSIGN_OR_RETURN(auto rows, db.Query("SELECT version FROM valet_schema WHERE id = 1"));
  return rows.size() == 0 ? 0 : rows.Int(0, 0);
}

}  // namespace

Result<std::int64_t> PgSchemaVersion(pg::Connection& db) {
  VALET_ASSIGN_OR_RETURN(auto exists, db.Query("SELECT to_regclass('valet_schema') IS NOT NULL"));
  if (!exists.Bool(0, 0)) return 0;
  VALET_ASSIGN_OR_RETURN(auto rows, db.Query("SELECT COALESCE(MAX(version), 0) FROM valet_schema"));
  return rows.Int(0, 0);
}

Status MigratePg(pg::Connection& db, std::span<const Migration> migrations) {
  for (std::size_t i = 0; i < migrations.size(); ++i) {
    if (migrations[i].version != static_cast<int>(i) + 1) {
      return Status::Internal("migration " + std::string(migrations[i].name) +
                              " is out of sequence: expected version " + std::to_string(i + 1));
    }
  }
  const auto newest = static_cast<std::int64_t>(migrations.size());
  while (true) {
    bool done = false;
    Status s = InTransaction(db, [&]() -> Status {
      // Read under the lock: another server may have migrated meanwhile.
      VALET_ASSIGN_OR_RETURN(auto current, LockedVersion(db));
      if (current > newest) {
        return Status::FailedPrecondition(
            db.where() + ": database schema is version " + std::to_string(current) +
            " but this valet knows versions up to " + std::to_string(newest) +
            "; run a newer valet-server or restore a backup");
      }
      if (current == newest) {
        done = true;
        return Status::Ok();
      }
      const Migration& m = migrations[static_cast<std::size_t>(current)];
      Status applied = db.Exec(m.sql);
      if (applied.ok()) {
        const pg::Param version[] = {pg::P(std::int64_t{m.version})};
        auto bumped = db.Query(
            "INSERT INTO valet_schema(id, version) VALUES (1, $1) "
            "ON CONFLICT (id) DO UPDATE SET version = EXCLUDED.version",
            version);
        applied = bumped.ok() ? Status::Ok() : bumped.status();
      }
      return applied.WithContext(db.where() + ": migration " + std::string(m.name) + " failed");
    });
    if (!s.ok()) return s;
    if (done) return Status::Ok();
  }
}

}  // namespace valet
