// Where valet-sim's robots start: a spawn file, vertices of a lot, or a
// default row-by-row layout.
#ifndef VALET_SIM_ADAPTER_SIM_SPAWN_H_
#define VALET_SIM_ADAPTER_SIM_SPAWN_H_

#include <string>
#include <string_view>
#include <vector>

#include "common/status.h"
#include "server/lot/lot.h"
#include "sim_adapter/sim/geometry.h"

namespace valet::sim {

// One `x y angle` line per robot (angle in radians); blank lines and `#`
// comments are skipped, CRLF is fine. Errors name the file and the line.
Result<std::vector<Pose2>> ParseSpawnText(std::string_view text, std::string_view file_name);
Result<std::vector<Pose2>> LoadSpawnFile(const std::string& path);

// "3,7,12" -> {3, 7, 12}.
Result<std::vector<VertexId>> ParseVertexList(std::string_view text);

// Robot i on vertex vertices[i], facing along that vertex's first edge (or
// +x when it has none). NOT_FOUND names a vertex the lot does not have.
Result<std::vector<Pose2>> SpawnOnLot(const Lot& lot, const std::vector<VertexId>& vertices);

// `count` robots facing +x in rows from the lower-left corner, `spacing`
// apart, so that none touch. Empty when they do not fit.
std::vector<Pose2> DefaultSpawn(int count, double arena_size, double spacing);

}  // namespace valet::sim

#endif  // VALET_SIM_ADAPTER_SIM_SPAWN_H_
