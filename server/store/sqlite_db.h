// A thin RAII wrapper over the SQLite C API: a connection and its prepared
// statements. Only prepared statements exist here — there is no way to run
// SQL built from strings with bound values, so injection cannot happen.
//
// Errors come back as Status values; SQLITE_BUSY maps to kUnavailable so
// callers can tell "another process holds the write lock" from corruption.
#ifndef VALET_SERVER_STORE_SQLITE_DB_H_
#define VALET_SERVER_STORE_SQLITE_DB_H_

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "common/status.h"

struct sqlite3;
struct sqlite3_stmt;

namespace valet::sqlite {

class Statement;

class Db {
 public:
  // Opens (creating if needed) the database file. `busy_timeout_ms` bounds
  // how long a call waits for another process's lock before kUnavailable.
  // `vfs` names a registered SQLite VFS (empty: the default); tests use one
  // that injects I/O faults.
  static Result<Db> Open(const std::string& path, int busy_timeout_ms, bool read_only = false,
                         const std::string& vfs = "");

  Db(Db&& other) noexcept;
  Db& operator=(Db&& other) noexcept;
  Db(const Db&) = delete;
  Db& operator=(const Db&) = delete;
  ~Db();

  // For fixed SQL without parameters only: pragmas, BEGIN/COMMIT, migration
  // files. Anything with a value in it goes through Prepare + Bind.
  Status Exec(std::string_view sql);
  Result<Statement> Prepare(std::string_view sql);

  // Reads a single-integer pragma such as user_version.
  Result<std::int64_t> PragmaInt(std::string_view name);

  sqlite3* raw() const { return db_; }
  const std::string& path() const { return path_; }

 private:
  Db(sqlite3* db, std::string path) : db_(db), path_(std::move(path)) {}
  sqlite3* db_ = nullptr;
  std::string path_;
};

class Statement {
 public:
  Statement() = default;  // empty until assigned from Db::Prepare
  Statement(Statement&& other) noexcept;
  Statement& operator=(Statement&& other) noexcept;
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  ~Statement();

  // Parameters are 1-based, as in SQLite.
  Statement& Bind(int index, std::int64_t value);
  Statement& Bind(int index, std::string_view value);
  Statement& Bind(int index, std::optional<std::int64_t> value);
  Statement& BindNull(int index);

  // Returns true while a row is available, false when done.
  Result<bool> Step();
  // Steps to completion, expecting no rows.
  Status Run();
  void Reset();  // also clears bindings

  std::int64_t ColumnInt(int index) const;
  std::optional<std::int64_t> ColumnOptionalInt(int index) const;
  std::string ColumnText(int index) const;
  bool ColumnIsNull(int index) const;

  // Rows changed by the last Run() of this statement's connection.
  int Changes() const;

  // Steps this statement took through a table scanned whole, over all its
  // runs (SQLITE_STMTSTATUS_FULLSCAN_STEP). A write that scans costs in
  // proportion to the table, which for the history tables grows forever.
  int FullScanSteps() const;
  // Virtual-machine steps over all its runs (SQLITE_STMTSTATUS_VM_STEP).
  int VmSteps() const;

 private:
  friend class Db;
  Statement(sqlite3_stmt* stmt, sqlite3* db) : stmt_(stmt), db_(db) {}
  sqlite3_stmt* stmt_ = nullptr;
  sqlite3* db_ = nullptr;
};

// Maps a SQLite result code and the connection's message to a Status.
Status ErrorStatus(sqlite3* db, int rc, std::string_view what);

}  // namespace valet::sqlite

#endif  // VALET_SERVER_STORE_SQLITE_DB_H_
