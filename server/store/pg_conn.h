// A thin RAII wrapper over libpq: one connection, its named prepared
// statements, and query results. Values only ever travel as bound
// parameters (PQexecPrepared / PQexecParams); Exec takes fixed SQL with no
// values in it (BEGIN, COMMIT, migration files), so injection cannot happen.
//
// Errors come back as Status values mapped from SQLSTATE: a lost or refused
// connection (class 08, 57P0x) is kUnavailable so the ledger can tell "the
// database is away" from a broken constraint (kInternal, as on SQLite).
#ifndef VALET_SERVER_STORE_PG_CONN_H_
#define VALET_SERVER_STORE_PG_CONN_H_

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "common/status.h"

struct pg_conn;
struct pg_result;

namespace valet::pg {

// A bound parameter in text form; nullopt is SQL NULL.
using Param = std::optional<std::string>;
inline Param P(std::int64_t v) { return std::to_string(v); }
inline Param P(std::string_view v) { return std::string(v); }
inline Param P(const std::string& v) { return v; }
inline Param P(const char* v) { return std::string(v); }
inline Param P(bool v) { return std::string(v ? "true" : "false"); }
inline Param P(const std::optional<std::int64_t>& v) {
  return v ? Param(std::to_string(*v)) : std::nullopt;
}
inline Param P(const std::optional<std::string>& v) { return v; }

// The SQLSTATE a fencing check raises (migrations/postgresql/0006_lease): this
// process's lease epoch is no longer the database's.
inline constexpr std::string_view kFencedSqlState = "VF001";

// The rows of one statement's answer.
class Rows {
 public:
  Rows() = default;
  explicit Rows(pg_result* r) : r_(r) {}
  Rows(Rows&& o) noexcept : r_(o.r_) { o.r_ = nullptr; }
  Rows& operator=(Rows&& o) noexcept;
  Rows(const Rows&) = delete;
  Rows& operator=(const Rows&) = delete;
  ~Rows();

  int size() const;
  bool IsNull(int row, int col) const;
  std::string Text(int row, int col) const;
  std::int64_t Int(int row, int col) const;
  std::optional<std::int64_t> OptionalInt(int row, int col) const;
  std::optional<std::string> OptionalText(int row, int col) const;
  bool Bool(int row, int col) const;  // 't' / 'f'
  std::int64_t Affected() const;      // rows an INSERT/UPDATE/DELETE touched

 private:
  pg_result* r_ = nullptr;
};

class Connection {
 public:
  // Connects to a libpq URI (postgresql://USER@HOST:PORT/DB?...). Waits at
  // most 5 s to connect unless the URI says connect_timeout.
  static Result<Connection> Open(const std::string& uri);

  Connection(Connection&& o) noexcept;
  Connection& operator=(Connection&& o) noexcept;
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;
  ~Connection();

  // Fixed SQL without values; may hold several statements (simple query protocol).
  Status Exec(std::string_view sql);
  // One statement with bound values, prepared unnamed for this call.
  Result<Rows> Query(std::string_view sql, std::span<const Param> params = {});

  // Prepares `sql` as `name` on this session, and remembers it so that
  // Reconnect prepares it again.
  Status Prepare(const std::string& name, std::string_view sql);
  Result<Rows> Run(const std::string& name, std::span<const Param> params);

  // Runs fixed session settings (SET ...) now and after every Reconnect.
  Status Configure(std::string_view sql);

  // False once the server closed the session (restart, network).
  bool Alive() const;
  // Opens the session again and re-prepares every statement.
  Status Reconnect();

  // The URI without its password, for messages and logs.
  const std::string& where() const { return where_; }

 private:
  Connection(pg_conn* c, std::string uri);
  Result<Rows> Check(pg_result* r, std::string_view what);
  Status PrepareOnServer(const std::string& name, const std::string& sql);

  pg_conn* c_ = nullptr;
  std::string uri_;
  std::string where_;
  std::vector<std::string> setup_;                             // Configure's SQL
  std::vector<std::pair<std::string, std::string>> prepared_;  // name, sql
};

// postgresql:// or postgres:// — libpq's URI schemes.
bool IsUri(std::string_view spec);
// "postgresql://u:secret@h/db" -> "postgresql://u:***@h/db"
std::string Redact(std::string_view uri);

}  // namespace valet::pg

#endif  // VALET_SERVER_STORE_PG_CONN_H_
