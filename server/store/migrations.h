// Schema migrations: the numbered files in migrations/, embedded at build
// time. Each is applied in its own transaction together with the bump of
// PRAGMA user_version, so a crash mid-migration leaves the previous version.
#ifndef VALET_SERVER_STORE_MIGRATIONS_H_
#define VALET_SERVER_STORE_MIGRATIONS_H_

#include <span>
#include <string_view>

#include "common/status.h"
#include "server/store/sqlite_db.h"

namespace valet {

struct Migration {
  int version;            // the file's number: 1 for 0001_init.sql
  std::string_view name;  // the file name without .sql
  std::string_view sql;
};

// All of migrations/*.sql, in version order.
std::span<const Migration> BundledMigrations();

// Brings `db` up to the newest of `migrations` (versions must be 1, 2, 3, …).
// FAILED_PRECONDITION when the database is newer than the newest migration:
// this binary is older than the data and must not touch it.
Status Migrate(sqlite::Db& db, std::span<const Migration> migrations);

}  // namespace valet

#endif  // VALET_SERVER_STORE_MIGRATIONS_H_
