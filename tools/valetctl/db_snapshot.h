// A private, consistent copy of a Valet database for the offline modes
// (--db). Reading the server's file in place would take locks the live
// server then waits on, and could see a half-copied WAL; SQLite's online
// backup copies one committed state instead, into a temp dir removed with
// the snapshot. The copy is switched out of WAL so it opens read-only
// without side files. A PostgreSQL URI (postgresql://…) is read in place:
// its audit source reads one committed state in a REPEATABLE READ
// transaction (ReadConsistently) and takes no lock a live server waits on.
#ifndef VALET_TOOLS_VALETCTL_DB_SNAPSHOT_H_
#define VALET_TOOLS_VALETCTL_DB_SNAPSHOT_H_

#include <filesystem>
#include <memory>
#include <string>

#include "common/status.h"
#include "server/audit/audit_source.h"

namespace valet::ctl {

class DbSnapshot {
 public:
  // NOT_FOUND when `database` does not exist; FAILED_PRECONDITION when it is
  // not a Valet database. A PostgreSQL URI is only remembered here.
  static Result<std::unique_ptr<DbSnapshot>> Take(const std::filesystem::path& database);
  ~DbSnapshot();
  DbSnapshot(const DbSnapshot&) = delete;
  DbSnapshot& operator=(const DbSnapshot&) = delete;

  const std::filesystem::path& original() const { return original_; }
  const std::filesystem::path& copy() const { return copy_; }
  // A read-only audit source over the copy (or over the PostgreSQL database).
  Result<std::unique_ptr<AuditSource>> OpenAudit() const;

 private:
  DbSnapshot(std::filesystem::path original, std::filesystem::path dir)
      : original_(std::move(original)), dir_(std::move(dir)), copy_(dir_ / "snapshot.db") {}
  std::filesystem::path original_;
  std::filesystem::path dir_;
  std::filesystem::path copy_;
};

}  // namespace valet::ctl

#endif  // VALET_TOOLS_VALETCTL_DB_SNAPSHOT_H_
