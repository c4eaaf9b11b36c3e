// The three output formats, in one place, so every command prints alike:
//   table  aligned columns for people, local human times (the default)
//   json   one object per line (JSON Lines), machine values (RFC 3339 UTC times)
//   csv    a header line, then one line per row (RFC 4180 quoting)
// A command describes its rows as Records of Cells; each Cell carries the
// machine value (json, csv) and the text people read (table).
#ifndef VALET_TOOLS_VALETCTL_OUTPUT_H_
#define VALET_TOOLS_VALETCTL_OUTPUT_H_

#include <cstdint>
#include <optional>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace valet::ctl {

enum class Format { kTable, kJson, kCsv };
std::optional<Format> ParseFormat(std::string_view name);

struct Cell {
  nlohmann::ordered_json value;  // json and csv, in column order
  std::string text;      // table

  static Cell Str(std::string s);
  static Cell Int(std::int64_t v);
  static Cell Bool(bool v);
  // `digits` after the point in the table; json keeps the full double.
  static Cell Num(double v, int digits);
  static Cell Null();  // "-" in a table, empty in csv, null in json
  static Cell Time(std::int64_t ms);  // 0 → Null
  static Cell Ids(const std::vector<std::int32_t>& ids);  // [1,6,10] / "1,6,10"
  static Cell Strings(const std::vector<std::string>& items);
  // Optional id: 0 (the wire's "none") → Null.
  static Cell IdOrNull(std::int64_t v) { return v == 0 ? Null() : Int(v); }
  static Cell StrOrNull(const std::string& s) { return s.empty() ? Null() : Str(s); }
};

struct Column {
  std::string name;
  bool in_table = true;  // false: too wide for people (hashes); json and csv only
};

using Record = std::vector<Cell>;  // one Cell per Column, in order

// Prints rows under `columns`. A table is aligned over all rows, so it is
// held until Finish; json and csv rows go out at once. With `stream`, a
// table is printed row by row with fixed widths instead (for `watch`).
class Printer {
 public:
  Printer(Format format, std::ostream& out, std::vector<Column> columns, bool stream = false);
  void Row(const Record& record);
  void Finish();  // prints a held table; idempotent

 private:
  Format format_;
  std::ostream& out_;
  std::vector<Column> columns_;  // all of them: json and csv print every one
  std::vector<std::size_t> shown_;  // indexes of the columns a table shows
  bool stream_;
  bool header_done_ = false;
  std::vector<std::vector<std::string>> held_;
};

// One object (lot, stats, the answer to a command): a table prints it as
// aligned "key  value" lines; json as one object; csv as header and one row.
void PrintObject(Format format, std::ostream& out, const std::vector<Column>& columns,
                 const Record& record);

// One record as the object `--format json` prints: column name → machine
// value, in column order (also the dashboard's JSON rows).
nlohmann::ordered_json ObjectOf(const std::vector<Column>& columns, const Record& record);

}  // namespace valet::ctl

#endif  // VALET_TOOLS_VALETCTL_OUTPUT_H_
