// A full, typed dump of a SQLite database read through a separate read-only
// connection, for tests that must prove a request changed nothing: every
// table listed in sqlite_master (rows ordered by the declared primary key,
// by rowid when there is none), the schema itself and PRAGMA user_version, all read
// in one read transaction (so one committed state, even while a WAL writer
// keeps committing).
#ifndef VALET_TESTS_SUPPORT_DB_DUMP_H_
#define VALET_TESTS_SUPPORT_DB_DUMP_H_

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace valet::testing {

// One cell, rendered as an SQL literal so that types stay distinct:
// NULL, 42, 2.5, 'text' (quotes doubled), x'00ff'.
using DbValue = std::string;

struct DbTable {
  std::vector<std::string> columns;
  std::vector<std::vector<DbValue>> rows;  // in key order

  // Index of `column`, or -1.
  int Column(const std::string& column) const;
};

struct DbDump {
  std::int64_t user_version = 0;
  std::vector<std::string> schema;        // "type name: sql" of every sqlite_master row, by name
  std::map<std::string, DbTable> tables;  // by table name
};

// Reads `path` read-only. nullopt with `error` set when it cannot be read.
std::optional<DbDump> DumpDatabase(const std::string& path, std::string* error);

// What differs between two dumps, one line per difference (a table or
// column added or removed, a row changed, added or removed, the schema or
// the version); empty when they are identical. `except` names tables left
// out of the comparison (the caller checks those itself).
std::string DiffDumps(const DbDump& before, const DbDump& after,
                      const std::vector<std::string>& except = {});

// The text of a 'quoted' DbValue ("" for NULL or a non-text value).
std::string TextOf(const DbValue& value);

}  // namespace valet::testing

#endif  // VALET_TESTS_SUPPORT_DB_DUMP_H_
