// The PostgreSQL schema: migrations/postgresql/NNNN_*.sql, embedded at build
// time, the same numbered steps as the SQLite files in migrations/. Each is
// applied in its own transaction together with the bump of valet_schema's
// version, under a transaction-level advisory lock so that several
// valet-server processes starting on one database migrate it once.
#ifndef VALET_SERVER_STORE_PG_MIGRATIONS_H_
#define VALET_SERVER_STORE_PG_MIGRATIONS_H_

#include <span>

#include "common/status.h"
#include "server/store/migrations.h"
#include "server/store/pg_conn.h"

namespace valet {

// All of migrations/postgresql/*.sql, in version order.
std::span<const Migration> BundledPgMigrations();

// Brings `db` up to the newest of `migrations` (versions must be 1, 2, 3, …).
// FAILED_PRECONDITION when the database is newer than the newest migration.
Status MigratePg(pg::Connection& db, std::span<const Migration> migrations);

// The schema version of `db`: 0 for a database Valet never migrated.
Result<std::int64_t> PgSchemaVersion(pg::Connection& db);

}  // namespace valet

#endif  // VALET_SERVER_STORE_PG_MIGRATIONS_H_
