#include "tests/support/db_dump.h"

#include <sqlite3.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <sstream>

namespace valet::testing {
namespace {

struct CloseDb {
  void operator()(sqlite3* db) const { sqlite3_close(db); }
};
struct FinalizeStmt {
  void operator()(sqlite3_stmt* s) const { sqlite3_finalize(s); }
};
using Db = std::unique_ptr<sqlite3, CloseDb>;
using Stmt = std::unique_ptr<sqlite3_stmt, FinalizeStmt>;

std::string QuoteIdent(const std::string& name) {
  std::string out = "\"";
  for (char c : name) {
    out += c;
    if (c == '"') out += '"';
  }
  return out + "\"";
}

DbValue Render(sqlite3_stmt* s, int i) {
  switch (sqlite3_column_type(s, i)) {
    case SQLITE_NULL:
      return "NULL";
    case SQLITE_INTEGER:
      return std::to_string(sqlite3_column_int64(s, i));
    case SQLITE_FLOAT: {
      char buf[40];
      std::snprintf(buf, sizeof buf, "%.17g", sqlite3_column_double(s, i));
      return buf;
    }
    case SQLITE_BLOB: {
      static constexpr char kHex[] = "0123456789abcdef";
      const auto* p = static_cast<const unsigned char*>(sqlite3_column_blob(s, i));
      const int n = sqlite3_column_bytes(s, i);
      std::string out = "x'";
      for (int k = 0; k < n; ++k) {
        out += kHex[p[k] >> 4];
        out += kHex[p[k] & 0xf];
      }
      return out + "'";
    }
    default: {
      const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(s, i));
      const std::string text(p == nullptr ? "" : p, static_cast<std::size_t>(sqlite3_column_bytes(s, i)));
      std::string out = "'";
      for (char c : text) {
        out += c;
        if (c == '\'') out += '\'';
      }
      return out + "'";
    }
  }
}

// Runs `sql`, calling `row` for each result row. False (with `error`) on failure.
template <typename F>
bool Query(sqlite3* db, const std::string& sql, std::string* error, F&& row) {
  sqlite3_stmt* raw = nullptr;
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &raw, nullptr) != SQLITE_OK) {
    *error = sql + ": " + sqlite3_errmsg(db);
    return false;
  }
  Stmt stmt(raw);
  while (true) {
    const int rc = sqlite3_step(raw);
    if (rc == SQLITE_DONE) return true;
    if (rc != SQLITE_ROW) {
      *error = sql + ": " + sqlite3_errmsg(db);
      return false;
    }
    row(raw);
  }
}

std::string RowText(const DbTable& t, const std::vector<DbValue>& row) {
  std::string out;
  for (std::size_t i = 0; i < row.size(); ++i) {
    out += (i == 0 ? "" : " ") + (i < t.columns.size() ? t.columns[i] : "?") + "=" + row[i];
  }
  return out;
}

}  // namespace

int DbTable::Column(const std::string& column) const {
  auto it = std::find(columns.begin(), columns.end(), column);
  return it == columns.end() ? -1 : static_cast<int>(it - columns.begin());
}

std::string TextOf(const DbValue& value) {
  if (value.size() < 2 || value.front() != '\'' || value.back() != '\'') return "";
  std::string out;
  for (std::size_t i = 1; i + 1 < value.size(); ++i) {
    out += value[i];
    if (value[i] == '\'') ++i;  // a doubled quote
  }
  return out;
}

std::optional<DbDump> DumpDatabase(const std::string& path, std::string* error) {
  sqlite3* raw = nullptr;
  // Read-only: the test must not be able to change what it checks. The
  // server's WAL stays readable alongside its writer.
  const int rc = sqlite3_open_v2(path.c_str(), &raw, SQLITE_OPEN_READONLY, nullptr);
  Db db(raw);
  if (rc != SQLITE_OK) {
    *error = "cannot open " + path + " read-only: " + (raw ? sqlite3_errmsg(raw) : "out of memory");
    return std::nullopt;
  }
  sqlite3_busy_timeout(raw, 10000);
  auto noop = [](sqlite3_stmt*) {};
  if (!Query(raw, "BEGIN", error, noop)) return std::nullopt;
  DbDump dump;
  bool ok = Query(raw, "PRAGMA user_version", error,
                  [&](sqlite3_stmt* s) { dump.user_version = sqlite3_column_int64(s, 0); });
  std::vector<std::string> names;
  ok = ok && Query(raw, "SELECT type, name, coalesce(sql, '') FROM sqlite_master ORDER BY type, name",
                   error, [&](sqlite3_stmt* s) {
                     const std::string type = reinterpret_cast<const char*>(sqlite3_column_text(s, 0));
                     const std::string name = reinterpret_cast<const char*>(sqlite3_column_text(s, 1));
                     const std::string sql = reinterpret_cast<const char*>(sqlite3_column_text(s, 2));
                     dump.schema.push_back(type + " " + name + ": " + sql);
                     if (type == "table") names.push_back(name);
                   });
  for (const std::string& name : names) {
    if (!ok) break;
    // By the declared primary key: a row rewritten with the same key and
    // values (INSERT OR REPLACE) is the same row even though SQLite gave it
    // a new rowid. Tables without one are ordered by rowid.
    std::vector<std::pair<int, std::string>> pk;
    ok = Query(raw, "PRAGMA table_info(" + QuoteIdent(name) + ")", error, [&](sqlite3_stmt* s) {
      const int k = sqlite3_column_int(s, 5);
      if (k > 0) pk.emplace_back(k, reinterpret_cast<const char*>(sqlite3_column_text(s, 1)));
    });
    std::sort(pk.begin(), pk.end());
    std::string order;
    for (const auto& [k, col] : pk) order += (order.empty() ? "" : ", ") + QuoteIdent(col);
    if (order.empty()) order = "rowid";
    DbTable& table = dump.tables[name];
    ok = ok && Query(raw, "SELECT * FROM " + QuoteIdent(name) + " ORDER BY " + order, error,
                     [&](sqlite3_stmt* s) {
                       const int n = sqlite3_column_count(s);
                       if (table.columns.empty()) {
                         for (int i = 0; i < n; ++i) table.columns.push_back(sqlite3_column_name(s, i));
                       }
                       std::vector<DbValue> row;
                       for (int i = 0; i < n; ++i) row.push_back(Render(s, i));
                       table.rows.push_back(std::move(row));
                     });
    if (ok && table.columns.empty()) {
      // An empty table still has columns: name them, so a dropped or added
      // column shows even then.
      ok = Query(raw, "PRAGMA table_info(" + QuoteIdent(name) + ")", error, [&](sqlite3_stmt* s) {
        table.columns.push_back(reinterpret_cast<const char*>(sqlite3_column_text(s, 1)));
      });
    }
  }
  std::string ignored;
  Query(raw, "COMMIT", &ignored, noop);
  if (!ok) return std::nullopt;
  return dump;
}

std::string DiffDumps(const DbDump& before, const DbDump& after,
                      const std::vector<std::string>& except) {
  std::ostringstream out;
  if (before.user_version != after.user_version) {
    out << "user_version " << before.user_version << " -> " << after.user_version << "\n";
  }
  if (before.schema != after.schema) out << "schema changed\n";
  std::vector<std::string> names;
  for (const auto& [name, t] : before.tables) names.push_back(name);
  for (const auto& [name, t] : after.tables) {
    if (before.tables.count(name) == 0) names.push_back(name);
  }
  for (const std::string& name : names) {
    if (std::find(except.begin(), except.end(), name) != except.end()) continue;
    auto b = before.tables.find(name);
    auto a = after.tables.find(name);
    if (b == before.tables.end() || a == after.tables.end()) {
      out << "table " << name << (b == before.tables.end() ? " added\n" : " removed\n");
      continue;
    }
    if (b->second.columns != a->second.columns) {
      out << "table " << name << ": columns changed\n";
      continue;
    }
    const auto& br = b->second.rows;
    const auto& ar = a->second.rows;
    const std::size_t common = std::min(br.size(), ar.size());
    for (std::size_t i = 0; i < common; ++i) {
      if (br[i] != ar[i]) {
        out << name << " row " << i << ": " << RowText(b->second, br[i]) << "  ->  "
            << RowText(a->second, ar[i]) << "\n";
      }
    }
    for (std::size_t i = common; i < br.size(); ++i) {
      out << name << " row removed: " << RowText(b->second, br[i]) << "\n";
    }
    for (std::size_t i = common; i < ar.size(); ++i) {
      out << name << " row added: " << RowText(a->second, ar[i]) << "\n";
    }
  }
  return out.str();
}

}  // namespace valet::testing
