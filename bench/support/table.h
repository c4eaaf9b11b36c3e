// valet-bench's tables: the common TextTable, printed as Markdown
// (PrintMarkdown) so a run can be pasted into bench/README.md as is, and
// the number formats of its cells.
#ifndef VALET_BENCH_SUPPORT_TABLE_H_
#define VALET_BENCH_SUPPORT_TABLE_H_

#include <string>

#include "common/text_table.h"

namespace valet::bench {

using Table = TextTable;

// "12.3", "0.045": `digits` significant decimals after the point.
std::string Fixed(double value, int digits = 1);
// "1234" style integer.
std::string Int(double value);

}  // namespace valet::bench

#endif  // VALET_BENCH_SUPPORT_TABLE_H_
