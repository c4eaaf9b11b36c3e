// The lots benchmarks run on, by the names of lots/*.toml.
#ifndef VALET_BENCH_SUPPORT_BUNDLED_LOTS_H_
#define VALET_BENCH_SUPPORT_BUNDLED_LOTS_H_

#include <string>
#include <vector>

#include "server/lot/lot.h"

namespace valet::bench {

// Loads lots/NAME.toml from the source tree, or a path ending in .toml.
// Throws std::runtime_error naming the file when it cannot be loaded: a
// benchmark without its lot has nothing to report.
Lot LoadLot(const std::string& name_or_path);
std::string LotFile(const std::string& name_or_path);

// "a,b,c" → {"a","b","c"}; empty items are dropped.
std::vector<std::string> SplitList(const std::string& text);

}  // namespace valet::bench

#endif  // VALET_BENCH_SUPPORT_BUNDLED_LOTS_H_
