#include "common/text_table.h"

#include <algorithm>
#include <cctype>

namespace valet {
namespace {

bool LooksNumeric(const std::string& s) {
  return !s.empty() && (std::isdigit(static_cast<unsigned char>(s[0])) || s[0] == '-' ||
                        s[0] == '.');
}

}  // namespace

std::vector<std::size_t> TextTable::Widths() const {
  std::vector<std::size_t> width(header_.size(), 0);
  for (std::size_t c = 0; c < header_.size(); ++c) width[c] = header_[c].size();
  for (const auto& row : rows_) {
    for (std::size_t c = 0; c < row.size() && c < width.size(); ++c) {
      width[c] = std::max(width[c], row[c].size());
    }
  }
  return width;
}

void TextTable::PrintMarkdown(std::ostream& out) const {
  const std::vector<std::size_t> width = Widths();
  const auto line = [&](const std::vector<std::string>& cells, bool header) {
    out << '|';
    for (std::size_t c = 0; c < width.size(); ++c) {
      const std::string cell = c < cells.size() ? cells[c] : "";
      const std::string pad(width[c] - cell.size(), ' ');
      out << ' ' << (!header && LooksNumeric(cell) ? pad + cell : cell + pad) << " |";
    }
    out << '\n';
  };
  line(header_, true);
  out << '|';
  for (std::size_t w : width) out << std::string(w + 2, '-') << '|';
  out << '\n';
  for (const auto& row : rows_) line(row, false);
  out.flush();
}

void TextTable::PrintAligned(std::ostream& out) const {
  const std::vector<std::size_t> width = Widths();
  out << AlignedLine(header_, width) << '\n';
  for (const auto& row : rows_) out << AlignedLine(row, width) << '\n';
  out.flush();
}

std::string AlignedLine(const std::vector<std::string>& cells,
                        const std::vector<std::size_t>& widths) {
  std::string line;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    line += cells[i];
    if (i + 1 < cells.size()) {
      const std::size_t width = i < widths.size() ? widths[i] : 0;
      const std::size_t pad = width > cells[i].size() ? width - cells[i].size() : 0;
      line += std::string(pad + 2, ' ');
    }
  }
  while (!line.empty() && line.back() == ' ') line.pop_back();
  return line;
}

std::string CsvField(std::string_view text) {
  if (text.find_first_of(",\"\r\n") == std::string_view::npos) return std::string(text);
  std::string out = "\"";
  for (char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
  return out;
}

std::string CsvLine(const std::vector<std::string>& fields) {
  std::string out;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (i > 0) out += ',';
    out += CsvField(fields[i]);
  }
  out += '\n';
  return out;
}

}  // namespace valet
