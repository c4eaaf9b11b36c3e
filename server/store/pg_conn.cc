#include "server/store/pg_conn.h"

#include <libpq-fe.h>

#include <cstdlib>
#include <utility>

namespace valet::pg {
namespace {

std::string Trimmed(const char* text) {
  std::string s = text != nullptr ? text : "";
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}

// SQLSTATE -> Code. Only what the ledger must tell apart: the database
// being away or busy (retry later), a fenced write, corruption, disk full.
Status ErrorStatus(std::string_view sqlstate, std::string message, bool connection_lost) {
  if (connection_lost || sqlstate.starts_with("08") || sqlstate == "57P01" ||
      sqlstate == "57P02" || sqlstate == "57P03") {
    return Status::Unavailable(message + " (the database is unreachable)");
  }
  if (sqlstate == kFencedSqlState) return Status::Aborted(message);
  if (sqlstate == "40001" || sqlstate == "40P01" || sqlstate == "55P03" ||
      sqlstate == "57014") {
    return Status::Unavailable(message + " (another transaction is in the way)");
  }
  if (sqlstate.starts_with("23")) return Status::Internal(message + " (constraint violated)");
  if (sqlstate.starts_with("53")) return Status::ResourceExhausted(message);
  if (sqlstate == "XX001" || sqlstate == "XX002") return Status::DataLoss(message);
  return Status::Internal(message);
}

}  // namespace

Rows& Rows::operator=(Rows&& o) noexcept {
  if (this != &o) {
    if (r_ != nullptr) PQclear(r_);
    r_ = std::exchange(o.r_, nullptr);
  }
  return *this;
}
Rows::~Rows() {
  if (r_ != nullptr) PQclear(r_);
}
int Rows::size() const { return r_ != nullptr ? PQntuples(r_) : 0; }
bool Rows::IsNull(int row, int col) const { return PQgetisnull(r_, row, col) != 0; }
std::string Rows::Text(int row, int col) const {
  return std::string(PQgetvalue(r_, row, col), static_cast<std::size_t>(PQgetlength(r_, row, col)));
}
std::int64_t Rows::Int(int row, int col) const {
  return std::strtoll(PQgetvalue(r_, row, col), nullptr, 10);
}
std::optional<std::int64_t> Rows::OptionalInt(int row, int col) const {
  if (IsNull(row, col)) return std::nullopt;
  return Int(row, col);
}
std::optional<std::string> Rows::OptionalText(int row, int col) const {
  if (IsNull(row, col)) return std::nullopt;
  return Text(row, col);
}
bool Rows::Bool(int row, int col) const { return PQgetvalue(r_, row, col)[0] == 't'; }
std::int64_t Rows::Affected() const {
  const char* n = r_ != nullptr ? PQcmdTuples(r_) : "";
  return n[0] == '\0' ? 0 : std::strtoll(n, nullptr, 10);
}

bool IsUri(std::string_view spec) {
  return spec.starts_with("postgresql://") || spec.starts_with("postgres://");
}

std::string Redact(std::string_view uri) {
  std::string s(uri);
  const auto scheme = s.find("://");
  if (scheme == std::string::npos) return s;
  const auto at = s.find('@', scheme + 3);
  const auto slash = s.find('/', scheme + 3);
  if (at == std::string::npos || (slash != std::string::npos && slash < at)) return s;
  const auto colon = s.find(':', scheme + 3);
  if (colon == std::string::npos || colon > at) return s;
  return s.replace(colon + 1, at - colon - 1, "***");
}

Result<Connection> Connection::Open(const std::string& uri) {
  // Later keywords win, so anything the URI says overrides ours. Over TCP,
  // keepalives and tcp_user_timeout turn a database host that vanished
  // without a word (power, partition) into an error within ~10 s instead of
  // a call blocked for the kernel's 15 minutes: the lease keeper must be
  // able to give up its lease, and the ledger to answer UNAVAILABLE.
  const char* keys[] = {"connect_timeout", "application_name", "keepalives", "keepalives_idle",
                        "keepalives_interval", "keepalives_count", "tcp_user_timeout", "dbname",
                        nullptr};
  const char* values[] = {"5", "valet", "1", "5", "2", "2", "10000", uri.c_str(), nullptr};
  pg_conn* c = PQconnectdbParams(keys, values, /*expand_dbname=*/1);
  if (c == nullptr) return Status::ResourceExhausted("libpq: out of memory");
  if (PQstatus(c) != CONNECTION_OK) {
    std::string message = "cannot connect to " + Redact(uri) + ": " + Trimmed(PQerrorMessage(c));
    PQfinish(c);
    return Status::Unavailable(std::move(message));
  }
  Connection conn(c, uri);
  // Notices (e.g. "relation already exists, skipping") are not errors.
  VALET_RETURN_IF_ERROR(conn.Exec("SET client_min_messages = warning"));
  return conn;
}

Connection::Connection(pg_conn* c, std::string uri)
    : c_(c), uri_(std::move(uri)), where_(Redact(uri_)) {}

Connection::Connection(Connection&& o) noexcept
    : c_(std::exchange(o.c_, nullptr)), uri_(std::move(o.uri_)), where_(std::move(o.where_)),
      setup_(std::move(o.setup_)), prepared_(std::move(o.prepared_)) {}

Connection& Connection::operator=(Connection&& o) noexcept {
  if (this != &o) {
    if (c_ != nullptr) PQfinish(c_);
    c_ = std::exchange(o.c_, nullptr);
    uri_ = std::move(o.uri_);
    where_ = std::move(o.where_);
    setup_ = std::move(o.setup_);
    prepared_ = std::move(o.prepared_);
  }
  return *this;
}

Connection::~Connection() {
  if (c_ != nullptr) PQfinish(c_);
}

Result<Rows> Connection::Check(pg_result* r, std::string_view what) {
  Rows rows(r);
  const ExecStatusType st = r != nullptr ? PQresultStatus(r) : PGRES_FATAL_ERROR;
  if (st == PGRES_COMMAND_OK || st == PGRES_TUPLES_OK) return rows;
  const char* state = r != nullptr ? PQresultErrorField(r, PG_DIAG_SQLSTATE) : nullptr;
  std::string message = std::string(what) + ": ";
  message += r != nullptr && PQresultErrorMessage(r)[0] != '\0'
                 ? Trimmed(PQresultErrorField(r, PG_DIAG_MESSAGE_PRIMARY))
                 : Trimmed(PQerrorMessage(c_));
  return ErrorStatus(state != nullptr ? state : "", std::move(message),
                     PQstatus(c_) != CONNECTION_OK);
}

Status Connection::Exec(std::string_view sql) {
  const std::string text(sql);
  auto r = Check(PQexec(c_, text.c_str()), where_);
  return r.ok() ? Status::Ok() : r.status();
}

namespace {
std::vector<const char*> Values(std::span<const Param> params) {
  std::vector<const char*> v;
  v.reserve(params.size());
  for (const Param& p : params) v.push_back(p ? p->c_str() : nullptr);
  return v;
}
}  // namespace

Result<Rows> Connection::Query(std::string_view sql, std::span<const Param> params) {
  const std::string text(sql);
  const auto values = Values(params);
  return Check(PQexecParams(c_, text.c_str(), static_cast<int>(params.size()), nullptr,
                            values.data(), nullptr, nullptr, 0),
               where_);
}

Status Connection::PrepareOnServer(const std::string& name, const std::string& sql) {
  auto r = Check(PQprepare(c_, name.c_str(), sql.c_str(), 0, nullptr),
                 where_ + ": preparing " + name);
  return r.ok() ? Status::Ok() : r.status();
}

Status Connection::Prepare(const std::string& name, std::string_view sql) {
  VALET_RETURN_IF_ERROR(PrepareOnServer(name, std::string(sql)));
  prepared_.emplace_back(name, std::string(sql));
  return Status::Ok();
}

Result<Rows> Connection::Run(const std::string& name, std::span<const Param> params) {
  const auto values = Values(params);
  return Check(PQexecPrepared(c_, name.c_str(), static_cast<int>(params.size()), values.data(),
                              nullptr, nullptr, 0),
               where_ + ": " + name);
}

Status Connection::Configure(std::string_view sql) {
  VALET_RETURN_IF_ERROR(Exec(sql));
  setup_.emplace_back(sql);
  return Status::Ok();
}

bool Connection::Alive() const { return c_ != nullptr && PQstatus(c_) == CONNECTION_OK; }

Status Connection::Reconnect() {
  VALET_ASSIGN_OR_RETURN(auto fresh, Open(uri_));
  auto statements = std::move(prepared_);
  auto setup = std::move(setup_);
  *this = std::move(fresh);
  setup_ = std::move(setup);
  for (const std::string& sql : setup_) {
    Status set = Exec(sql);
    if (!set.ok()) {
      prepared_ = std::move(statements);
      PQfinish(c_);
      c_ = nullptr;
      return set;
    }
  }
  for (const auto& [name, sql] : statements) {
    Status prepared = PrepareOnServer(name, sql);
    if (!prepared.ok()) {
      // Half-prepared is no session to run on: drop it so the next call
      // reconnects and prepares everything again.
      PQfinish(c_);
      c_ = nullptr;
      prepared_ = std::move(statements);
      return prepared;
    }
  }
  prepared_ = std::move(statements);
  return Status::Ok();
}

}  // namespace valet::pg
