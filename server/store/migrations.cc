#include "server/store/migrations.h"

#include <string>

namespace valet {

Status Migrate(sqlite::Db& db, std::span<const Migration> migrations) {
  for (std::size_t i = 0; i < migrations.size(); ++i) {
    if (migrations[i].version != static_cast<int>(i) + 1) {
      return Status::Internal("migration " + std::string(migrations[i].name) +
                              " is out of sequence: expected version " + std::to_string(i + 1));
    }
  }
  VALET_ASSIGN_OR_RETURN(auto current, db.PragmaInt("user_version"));
  const auto newest = static_cast<std::int64_t>(migrations.size());
  if (current > newest) {
    return Status::FailedPrecondition(
        db.path() + ": database schema is version " + std::to_string(current) +
        " but this valet knows versions up to " + std::to_string(newest) +
        "; run a newer valet-server or restore a backup");
  }
  for (const Migration& m : migrations) {
    if (m.version <= current) continue;
    VALET_RETURN_IF_ERROR(db.Exec("BEGIN IMMEDIATE"));
    Status applied = db.Exec(m.sql);
    if (applied.ok()) {
      // PRAGMA cannot take a bound parameter; the version is an integer we own.
      applied = db.Exec("PRAGMA user_version = " + std::to_string(m.version));
    }
    if (applied.ok()) applied = db.Exec("COMMIT");
    if (!applied.ok()) {
      (void)db.Exec("ROLLBACK");
      return applied.WithContext(db.path() + ": migration " + std::string(m.name) + " failed");
    }
  }
  return Status::Ok();
}

}  // namespace valet
