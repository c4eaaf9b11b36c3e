// Writes a lot back out as the two files the loaders read, so generated lots
// can be committed and reloaded unchanged (ParseGraph ∘ FormatGraph is identity).
#ifndef VALET_SERVER_LOT_LOT_WRITER_H_
#define VALET_SERVER_LOT_LOT_WRITER_H_

#include <string>
#include <string_view>

#include "server/lot/lot.h"

namespace valet {

// The paper's graph format: count, "X;Y" lines, "id;n;n;" lines, '\n' endings.
// Numbers use the shortest text that reads back as the same double.
// REQUIRES: ids are contiguous and start at 0 or 1 (true of every lot loaded
// from a graph file or generated), since the format numbers vertices by line.
std::string FormatGraph(const Lot& lot);

// A lot file naming `graph_file_name`, with every role and every policy field.
std::string FormatLotToml(const Lot& lot, std::string_view graph_file_name);

}  // namespace valet

#endif  // VALET_SERVER_LOT_LOT_WRITER_H_
