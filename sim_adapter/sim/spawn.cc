#include "sim_adapter/sim/spawn.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <system_error>

namespace valet::sim {
namespace {

bool ParseDouble(std::string_view token, double& out) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), out);
  return ec == std::errc() && ptr == token.data() + token.size() && std::isfinite(out);
}

}  // namespace

Result<std::vector<Pose2>> ParseSpawnText(std::string_view text, std::string_view file_name) {
  std::vector<Pose2> poses;
  int line_no = 0;
  size_t start = 0;
  while (start < text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(start, end - start);
    start = end + 1;
    ++line_no;
    if (size_t hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
    std::vector<std::string_view> fields;
    size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
      size_t s = i;
      while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
      if (i > s) fields.push_back(line.substr(s, i - s));
    }
    if (fields.empty()) continue;
    const std::string where = std::string(file_name) + ":" + std::to_string(line_no);
    if (fields.size() != 3) {
      return Status::InvalidArgument(where + ": expected 3 fields \"x y angle\", found " +
                                     std::to_string(fields.size()));
    }
    Pose2 p;
    if (!ParseDouble(fields[0], p.position.x) || !ParseDouble(fields[1], p.position.y) ||
        !ParseDouble(fields[2], p.angle_rad)) {
      return Status::InvalidArgument(where + ": \"x y angle\" must be finite numbers");
    }
    poses.push_back(p);
  }
  return poses;
}

Result<std::vector<Pose2>> LoadSpawnFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::NotFound(path + ": cannot open spawn file");
  std::ostringstream text;
  text << in.rdbuf();
  return ParseSpawnText(text.str(), path);
}

Result<std::vector<VertexId>> ParseVertexList(std::string_view text) {
  std::vector<VertexId> ids;
  size_t start = 0;
  while (start <= text.size()) {
    size_t comma = text.find(',', start);
    if (comma == std::string_view::npos) comma = text.size();
    std::string_view item = text.substr(start, comma - start);
    while (!item.empty() && item.front() == ' ') item.remove_prefix(1);
    while (!item.empty() && item.back() == ' ') item.remove_suffix(1);
    VertexId id = 0;
    auto [ptr, ec] = std::from_chars(item.data(), item.data() + item.size(), id);
    if (item.empty() || ec != std::errc() || ptr != item.data() + item.size()) {
      return Status::InvalidArgument("--spawn: \"" + std::string(item) +
                                     "\" is not a vertex id (expected V0,V1,...)");
    }
    ids.push_back(id);
    start = comma + 1;
  }
  return ids;
}

Result<std::vector<Pose2>> SpawnOnLot(const Lot& lot, const std::vector<VertexId>& vertices) {
  std::vector<Pose2> poses;
  for (VertexId id : vertices) {
    const Vertex* v = lot.Find(id);
    if (v == nullptr) {
      return Status::NotFound("--spawn: lot " + lot.name() + " has no vertex " +
                              std::to_string(id));
    }
    Pose2 p;
    p.position = {v->position.x, v->position.y};
    if (!v->neighbours.empty()) {
      const Vertex* next = lot.Find(v->neighbours.front());
      if (next != nullptr) {
        p.angle_rad = std::atan2(next->position.y - v->position.y,
                                 next->position.x - v->position.x);
      }
    }
    poses.push_back(p);
  }
  return poses;
}

std::vector<Pose2> DefaultSpawn(int count, double arena_size, double spacing) {
  std::vector<Pose2> poses;
  const int per_row = static_cast<int>(std::floor((arena_size - spacing) / spacing));
  if (per_row <= 0 || count > per_row * per_row) return poses;
  for (int i = 0; i < count; ++i) {
    poses.push_back({{spacing * (1 + i % per_row), spacing * (1 + i / per_row)}, 0});
  }
  return poses;
}

}  // namespace valet::sim
