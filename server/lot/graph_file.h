// The paper's graph format (appendix B), as real files write it:
//
//   N                      vertex count, a positive integer
//   X;Y                    N coordinate lines, in the arena 0..100
//   id;neighbour;…         N adjacency lines, one per vertex, any order
//
// Tolerated: CRLF, blank lines anywhere, spaces or tabs around fields, a
// trailing ';' on coordinate and adjacency lines.
//
// Ids: the paper says 0-based, seed-16 is 1-based. The base is the smallest
// id that starts an adjacency line, and must be 0 or 1; the i-th coordinate
// line (counting from 0) is then vertex base + i, and every id must lie in
// base..base+N-1.
//
// The N lines after the count are the coordinate block and the rest the
// adjacency block; so a missing or extra line surfaces where the two blocks
// meet or at the end of the file, in terms of what was expected there.
//
// Every error is INVALID_ARGUMENT "FILE:LINE: expected …, found …".
#ifndef VALET_SERVER_LOT_GRAPH_FILE_H_
#define VALET_SERVER_LOT_GRAPH_FILE_H_

#include <filesystem>
#include <string_view>
#include <vector>

#include "common/status.h"
#include "server/lot/lot.h"

namespace valet {

struct GraphFile {
  VertexId first_id = 0;          // 0 or 1, as decided from the adjacency lines
  std::vector<Vertex> vertices;   // sorted by id; roles all kNone
};

// allow_one_way: accept a → b without b → a (the lot's one_way_lanes).
Result<GraphFile> ParseGraph(std::string_view text, std::string_view file_name, bool allow_one_way);

// Reads `path` and parses it, naming the file as given in messages.
// NOT_FOUND when the file cannot be read.
Result<GraphFile> LoadGraphFile(const std::filesystem::path& path, bool allow_one_way);

}  // namespace valet

#endif  // VALET_SERVER_LOT_GRAPH_FILE_H_
