#include "tools/valetctl/output.h"

#include <algorithm>
#include <cctype>
#include <cmath>

#include <fmt/format.h>

#include "common/text_table.h"
#include "tools/valetctl/time_text.h"

namespace valet::ctl {
namespace {

// What csv prints for a machine value: strings bare, lists comma-joined.
std::string PlainText(const nlohmann::ordered_json& v) {
  if (v.is_null()) return "";
  if (v.is_string()) return v.get<std::string>();
  if (v.is_array()) {
    std::string out;
    for (const auto& item : v) {
      if (!out.empty()) out += ",";
      out += PlainText(item);
    }
    return out;
  }
  return v.dump();
}

std::string Upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

// Fixed widths of a streamed table: wide enough for most values; a longer
// value pushes the rest of its line right rather than being cut.
std::size_t StreamWidth(const std::string& name) {
  if (name == "at") return 27;       // "2025-03-04 12:34:56.789 CET"
  if (name == "kind") return 17;     // "mission_cancelled"
  if (name == "seq") return 5;
  if (name == "detail") return 0;
  return std::max<std::size_t>(name.size(), 8);
}

}  // namespace

nlohmann::ordered_json ObjectOf(const std::vector<Column>& columns, const Record& record) {
  nlohmann::ordered_json obj = nlohmann::ordered_json::object();
  for (std::size_t i = 0; i < columns.size() && i < record.size(); ++i) {
    obj[columns[i].name] = record[i].value;
  }
  return obj;
}

std::optional<Format> ParseFormat(std::string_view name) {
  if (name == "table") return Format::kTable;
  if (name == "json") return Format::kJson;
  if (name == "csv") return Format::kCsv;
  return std::nullopt;
}

Cell Cell::Str(std::string s) { return Cell{s, s}; }
Cell Cell::Int(std::int64_t v) { return Cell{v, std::to_string(v)}; }
Cell Cell::Bool(bool v) { return Cell{v, v ? "yes" : "no"}; }
Cell Cell::Num(double v, int digits) {
  if (!std::isfinite(v)) return Null();
  return Cell{v, fmt::format("{:.{}f}", v, digits)};
}
Cell Cell::Null() { return Cell{nullptr, "-"}; }
Cell Cell::Time(std::int64_t ms) {
  if (ms == 0) return Null();
  return Cell{Rfc3339Utc(ms), LocalHumanTime(ms)};
}
Cell Cell::Ids(const std::vector<std::int32_t>& ids) {
  nlohmann::ordered_json arr = nlohmann::ordered_json::array();
  std::string text;
  for (std::int32_t id : ids) {
    arr.push_back(id);
    if (!text.empty()) text += ",";
    text += std::to_string(id);
  }
  return Cell{arr, text.empty() ? "-" : text};
}
Cell Cell::Strings(const std::vector<std::string>& items) {
  nlohmann::ordered_json arr = nlohmann::ordered_json::array();
  std::string text;
  for (const std::string& s : items) {
    arr.push_back(s);
    if (!text.empty()) text += ",";
    text += s;
  }
  return Cell{arr, text.empty() ? "-" : text};
}

Printer::Printer(Format format, std::ostream& out, std::vector<Column> columns, bool stream)
    : format_(format), out_(out), columns_(std::move(columns)), stream_(stream) {
  for (std::size_t i = 0; i < columns_.size(); ++i) {
    if (columns_[i].in_table) shown_.push_back(i);
  }
}

void Printer::Row(const Record& record) {
  switch (format_) {
    case Format::kJson:
      out_ << ObjectOf(columns_, record).dump() << '\n';
      out_.flush();
      return;
    case Format::kCsv: {
      if (!header_done_) {
        std::vector<std::string> names;
        for (const Column& c : columns_) names.push_back(c.name);
        out_ << CsvLine(names);
        header_done_ = true;
      }
      std::vector<std::string> fields;
      for (const Cell& cell : record) fields.push_back(PlainText(cell.value));
      out_ << CsvLine(fields);
      out_.flush();
      return;
    }
    case Format::kTable:
      break;
  }
  // Table: only the columns people read (no hashes).
  std::vector<std::string> texts;
  for (std::size_t i : shown_) texts.push_back(i < record.size() ? record[i].text : "-");
  if (!stream_) {
    held_.push_back(std::move(texts));
    return;
  }
  std::vector<std::size_t> widths;
  for (std::size_t i : shown_) widths.push_back(StreamWidth(columns_[i].name));
  if (!header_done_) {
    std::vector<std::string> names;
    for (std::size_t i : shown_) names.push_back(Upper(columns_[i].name));
    out_ << AlignedLine(names, widths) << '\n';
    header_done_ = true;
  }
  out_ << AlignedLine(texts, widths) << '\n';
  out_.flush();
}

void Printer::Finish() {
  if (format_ != Format::kTable || stream_) return;
  if (held_.empty() && header_done_) return;
  std::vector<std::string> names;
  for (std::size_t i : shown_) names.push_back(Upper(columns_[i].name));
  TextTable table(std::move(names));
  for (auto& row : held_) table.Add(std::move(row));
  table.PrintAligned(out_);
  held_.clear();
  header_done_ = true;
}

void PrintObject(Format format, std::ostream& out, const std::vector<Column>& columns,
                 const Record& record) {
  if (format == Format::kJson) {
    out << ObjectOf(columns, record).dump() << '\n';
    return;
  }
  if (format == Format::kCsv) {
    std::vector<std::string> names;
    std::vector<std::string> fields;
    for (std::size_t i = 0; i < columns.size() && i < record.size(); ++i) {
      names.push_back(columns[i].name);
      fields.push_back(PlainText(record[i].value));
    }
    out << CsvLine(names);
    out << CsvLine(fields);
    return;
  }
  std::size_t width = 0;
  for (const Column& c : columns) width = std::max(width, c.name.size());
  for (std::size_t i = 0; i < columns.size() && i < record.size(); ++i) {
    if (!columns[i].in_table) continue;
    out << columns[i].name << std::string(width - columns[i].name.size() + 2, ' ')
        << record[i].text << '\n';
  }
}

}  // namespace valet::ctl
