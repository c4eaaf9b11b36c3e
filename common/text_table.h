// Text tables and CSV fields, for every tool that prints rows: valetctl's
// table and csv formats and valet-bench's Markdown tables. One width rule
// (a column is as wide as its widest cell, header included) and one CSV
// quoting rule, whatever the layout.
#ifndef VALET_COMMON_TEXT_TABLE_H_
#define VALET_COMMON_TEXT_TABLE_H_

#include <cstddef>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

namespace valet {

class TextTable {
 public:
  explicit TextTable(std::vector<std::string> header) : header_(std::move(header)) {}
  void Add(std::vector<std::string> row) { rows_.push_back(std::move(row)); }
  bool empty() const { return rows_.empty(); }

  // Markdown-compatible, to paste into a README as is: "| a | b |" with a
  // separator line under the header; cells that look like numbers are
  // right-aligned.
  void PrintMarkdown(std::ostream& out) const;
  // For people at a terminal: columns two spaces apart, left-aligned, no
  // trailing blanks (AlignedLine).
  void PrintAligned(std::ostream& out) const;

  // For each column of the header, the longest of its header and its cells
  // (cells past the header's columns are not counted).
  std::vector<std::size_t> Widths() const;

 private:
  std::vector<std::string> header_;
  std::vector<std::vector<std::string>> rows_;
};

// One line of an aligned table: each cell padded to its width, two spaces
// between columns; a cell longer than its width pushes the rest right
// rather than being cut. No trailing blanks, no newline.
std::string AlignedLine(const std::vector<std::string>& cells,
                        const std::vector<std::size_t>& widths);

// RFC 4180: quoted when it holds a comma, quote, CR or LF; quotes doubled.
std::string CsvField(std::string_view text);
// The fields joined by commas, each CsvField-quoted, and a newline.
std::string CsvLine(const std::vector<std::string>& fields);

}  // namespace valet

#endif  // VALET_COMMON_TEXT_TABLE_H_
