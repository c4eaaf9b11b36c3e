// The lot file (TOML): which graph, what each vertex is for, and the policy.
//
//   name  = "seed-16"                 # optional; defaults to the file's stem
//   graph = "seed-16.graph"           # required; relative to this file
//   [roles]                           # optional; unlisted vertices have no role
//   dropoff  = [1]
//   pickup   = [4]
//   charging = [13, 16]
//   parking  = [2, 3, 5, 8, 9, 12, 14, 15]
//   [policy]                          # optional; missing keys keep Policy's defaults
//   battery_low = 0.3
//   ...                               # every Policy field, by its field name
//
// A role may sit on an intersection (the summary warns about it); a vertex
// may have one role at most. Unknown keys anywhere are errors, so a typo
// cannot silently fall back to a default.
#ifndef VALET_SERVER_LOT_LOT_FILE_H_
#define VALET_SERVER_LOT_LOT_FILE_H_

#include <filesystem>
#include <string_view>

#include "common/status.h"
#include "server/lot/lot.h"

namespace valet {

// Errors are INVALID_ARGUMENT "FILE:LINE: what was wrong", naming the key
// (toml++ syntax errors keep their line and column); a graph file error names
// the graph file and its line instead. NOT_FOUND when a file cannot be read.
Result<Lot> LoadLotFile(const std::filesystem::path& toml);

// The same, for lot-file text already in memory that claims to live at
// `toml_path` (the graph is read relative to it). Used by the fuzzer.
Result<Lot> ParseLotFile(std::string_view text, const std::filesystem::path& toml_path);

}  // namespace valet

#endif  // VALET_SERVER_LOT_LOT_FILE_H_
