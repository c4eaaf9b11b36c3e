#include "tools/valetctl/db_snapshot.h"

#include <sqlite3.h>
#include <unistd.h>

#include "server/store/open_store.h"

namespace valet::ctl {
namespace {

// Closes a raw connection on every path out.
struct Conn {
  sqlite3* db = nullptr;
  ~Conn() { sqlite3_close(db); }
};

Status Complaint(const std::string& what, sqlite3* db) {
  return Status::Unavailable(what + ": " + (db ? sqlite3_errmsg(db) : "out of memory"));
}

}  // namespace

Result<std::unique_ptr<DbSnapshot>> DbSnapshot::Take(const std::filesystem::path& database) {
  if (IsPostgresSpec(database.string())) {
    return std::unique_ptr<DbSnapshot>(new DbSnapshot(database, {}));
  }
  std::error_code ec;
  if (!std::filesystem::is_regular_file(database, ec)) {
    return Status::NotFound(database.string() +
                            ": no such database file; give the file valet-server was started "
                            "with (valet-server --db FILE, default valet.db in its directory)");
  }
  std::string pattern =
      (std::filesystem::temp_directory_path() / "valetctl-snapshot-XXXXXX").string();
  if (mkdtemp(pattern.data()) == nullptr) {
    return Status::Unavailable("cannot create a temp dir for the database copy under " +
                               std::filesystem::temp_directory_path().string());
  }
  std::unique_ptr<DbSnapshot> snap(new DbSnapshot(database, pattern));

  Conn from;
  if (sqlite3_open_v2(database.c_str(), &from.db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    return Complaint("cannot open " + database.string(), from.db);
  }
  sqlite3_busy_timeout(from.db, 5000);
  Conn to;
  if (sqlite3_open_v2(snap->copy_.c_str(), &to.db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE,
                      nullptr) != SQLITE_OK) {
    return Complaint("cannot create " + snap->copy_.string(), to.db);
  }
  sqlite3_backup* backup = sqlite3_backup_init(to.db, "main", from.db, "main");
  if (backup == nullptr) return Complaint("cannot copy " + database.string(), to.db);
  const int step = sqlite3_backup_step(backup, -1);  // all pages, one consistent read
  sqlite3_backup_finish(backup);
  if (step != SQLITE_DONE) {
    if (step == SQLITE_NOTADB) {
      return Status::FailedPrecondition(database.string() + " is not an SQLite database");
    }
    return Complaint("cannot copy " + database.string(), to.db);
  }
  if (sqlite3_exec(to.db, "PRAGMA journal_mode=DELETE", nullptr, nullptr, nullptr) != SQLITE_OK) {
    return Complaint("cannot prepare the copy of " + database.string(), to.db);
  }
  return snap;
}

DbSnapshot::~DbSnapshot() {
  if (dir_.empty()) return;  // PostgreSQL: nothing was copied
  std::error_code ignored;
  std::filesystem::remove_all(dir_, ignored);
}

Result<std::unique_ptr<AuditSource>> DbSnapshot::OpenAudit() const {
  if (dir_.empty()) return OpenAuditSource(original_.string());
  auto source = OpenAuditSource(copy_.string());
  if (!source.ok()) {
    // Name the file the operator gave, not our temp copy.
    std::string message = source.status().message();
    const std::string tmp = copy_.string();
    if (auto at = message.find(tmp); at != std::string::npos) {
      message.replace(at, tmp.size(), original_.string());
    }
    return Status(source.status().code(), message);
  }
  return source;
}

}  // namespace valet::ctl
