// A plain-text table for stdout: columns padded to their widest cell, numbers
// right-aligned, so a run can be pasted into bench/README.md as is.
#ifndef VALET_BENCH_SUPPORT_TABLE_H_
#define VALET_BENCH_SUPPORT_TABLE_H_

#include <ostream>
#include <string>
#include <vector>

namespace valet::bench {

class Table {
 public:
  explicit Table(std::vector<std::string> header) : header_(std::move(header)) {}
  void Add(std::vector<std::string> row) { rows_.push_back(std::move(row)); }
  bool empty() const { return rows_.empty(); }
  // Markdown-compatible: "| a | b |" with a separator line under the header.
  void Print(std::ostream& out) const;

 private:
  std::vector<std::string> header_;
  std::vector<std::vector<std::string>> rows_;
};

// "12.3", "0.045": `digits` significant decimals after the point.
std::string Fixed(double value, int digits = 1);
// "1234" style integer.
std::string Int(double value);

}  // namespace valet::bench

#endif  // VALET_BENCH_SUPPORT_TABLE_H_
