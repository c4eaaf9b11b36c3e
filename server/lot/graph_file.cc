#include "server/lot/graph_file.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>

#include "server/lot/text_file.h"

namespace valet {
namespace {

constexpr double kArenaMin = 0.0;
constexpr double kArenaMax = 100.0;
constexpr std::size_t kMaxQuoted = 60;

struct Line {
  int number;             // 1-based, counting blank lines
  std::string_view text;  // trimmed, never empty
};

std::string_view Trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t");
  return s.substr(first, last - first + 1);
}

std::string Quote(std::string_view s) {
  if (s.empty()) return "an empty field";
  if (s.size() > kMaxQuoted) return "'" + std::string(s.substr(0, kMaxQuoted)) + "…'";
  return "'" + std::string(s) + "'";
}

// Fields of a ';'-separated line, trimmed; one trailing empty field (a
// trailing ';') is dropped because real files have it or not.
std::vector<std::string_view> Fields(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  while (true) {
    const auto end = line.find(';', start);
    fields.push_back(Trim(line.substr(start, end == std::string_view::npos ? end : end - start)));
    if (end == std::string_view::npos) break;
    start = end + 1;
  }
  if (fields.size() > 1 && fields.back().empty()) fields.pop_back();
  return fields;
}

std::optional<std::int32_t> ParseInt(std::string_view s) {
  std::int32_t value = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (ec != std::errc() || end != s.data() + s.size() || s.empty()) return std::nullopt;
  return value;
}

std::optional<double> ParseDouble(std::string_view s) {
  double value = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (ec != std::errc() || end != s.data() + s.size() || s.empty() || !std::isfinite(value)) {
    return std::nullopt;
  }
  return value;
}

std::string Str(std::int64_t n) { return std::to_string(n); }

class GraphParser {
 public:
  GraphParser(std::string_view text, std::string_view file_name, bool allow_one_way)
      : file_name_(file_name), allow_one_way_(allow_one_way) {
    SplitLines(text);
  }

  Result<GraphFile> Parse() {
    VALET_RETURN_IF_ERROR(ParseCount());
    VALET_RETURN_IF_ERROR(ParseCoordinates());
    VALET_RETURN_IF_ERROR(ParseAdjacency());
    if (!allow_one_way_) VALET_RETURN_IF_ERROR(CheckTwoWay());
    GraphFile graph;
    graph.first_id = base_;
    graph.vertices.resize(positions_.size());
    for (std::size_t i = 0; i < positions_.size(); ++i) {
      Vertex& v = graph.vertices[i];
      v.id = base_ + static_cast<VertexId>(i);
      v.position = positions_[i];
      v.neighbours = std::move(adjacency_[i].neighbours);
    }
    return graph;
  }

 private:
  struct Adjacency {
    int line = 0;  // 0 until the vertex's line is seen
    std::vector<VertexId> neighbours;
  };

  void SplitLines(std::string_view text) {
    int number = 0;
    std::size_t start = 0;
    while (start < text.size()) {
      auto end = text.find('\n', start);
      if (end == std::string_view::npos) end = text.size();
      std::string_view raw = text.substr(start, end - start);
      if (!raw.empty() && raw.back() == '\r') raw.remove_suffix(1);
      ++number;
      if (std::string_view t = Trim(raw); !t.empty()) lines_.push_back({number, t});
      start = end + 1;
    }
    end_of_file_line_ = number + 1;
  }

  Status Error(int line, std::string_view expected, std::string_view found) const {
    std::string m(file_name_);
    m += ":" + Str(line) + ": expected ";
    m += expected;
    m += ", found ";
    m += found;
    return Status::InvalidArgument(std::move(m));
  }

  std::string IdRange() const { return Str(base_) + ".." + Str(std::int64_t{base_} + count_ - 1); }

  Status ParseCount() {
    if (lines_.empty()) return Error(end_of_file_line_, "a vertex count", "end of file");
    const Line& line = lines_[0];
    const auto count = ParseInt(line.text);
    if (!count || *count <= 0) return Error(line.number, "a positive vertex count", Quote(line.text));
    count_ = *count;
    return Status::Ok();
  }

  Status ParseCoordinates() {
    const std::size_t available = lines_.size() - 1;
    if (available < static_cast<std::size_t>(count_)) {
      return Error(end_of_file_line_, Str(count_) + " coordinate lines (the count on line " +
                                          Str(lines_[0].number) + ")",
                   "end of file after " + Str(static_cast<std::int64_t>(available)));
    }
    positions_.reserve(static_cast<std::size_t>(count_));
    for (std::int32_t i = 0; i < count_; ++i) {
      const Line& line = lines_[1 + static_cast<std::size_t>(i)];
      const auto fields = Fields(line.text);
      const std::string which = "coordinate line " + Str(i + 1) + " of " + Str(count_);
      if (fields.size() != 2) return Error(line.number, which + " as X;Y", Quote(line.text));
      Point p;
      for (int axis = 0; axis < 2; ++axis) {
        const char* name = axis == 0 ? "X" : "Y";
        const std::string_view field = fields[static_cast<std::size_t>(axis)];
        const auto value = ParseDouble(field);
        if (!value) return Error(line.number, std::string("a number for ") + name, Quote(field));
        if (*value < kArenaMin || *value > kArenaMax) {
          return Error(line.number, std::string(name) + " in 0..100 (the arena)", std::string(field));
        }
        (axis == 0 ? p.x : p.y) = *value;
      }
      positions_.push_back(p);
    }
    return Status::Ok();
  }

  Status ParseAdjacency() {
    const std::size_t first = 1 + static_cast<std::size_t>(count_);
    const std::size_t present = lines_.size() - first;
    if (present == 0) {
      return Error(end_of_file_line_, Str(count_) + " adjacency lines after the coordinates", "end of file");
    }
    VALET_RETURN_IF_ERROR(CheckBlockBoundary(first, present));
    if (present > static_cast<std::size_t>(count_)) {
      const Line& extra = lines_[first + static_cast<std::size_t>(count_)];
      return Error(extra.number,
                   "end of file after " + Str(count_) + " coordinate and " + Str(count_) +
                       " adjacency lines (the count on line " + Str(lines_[0].number) + ")",
                   Quote(extra.text));
    }

    // The base needs every line's id, so ids are read in a first pass.
    std::vector<std::vector<std::string_view>> fields(present);
    std::vector<VertexId> ids(present);
    std::size_t smallest = 0;
    for (std::size_t k = 0; k < present; ++k) {
      const Line& line = lines_[first + k];
      fields[k] = Fields(line.text);
      const auto id = ParseInt(fields[k][0]);
      if (!id) return Error(line.number, "an adjacency line starting with a vertex id", Quote(line.text));
      ids[k] = *id;
      if (ids[k] < ids[smallest]) smallest = k;
    }
    if (ids[smallest] != 0 && ids[smallest] != 1) {
      return Error(lines_[first + smallest].number, "vertex ids starting at 0 or 1",
                   "smallest id " + Str(ids[smallest]));
    }
    base_ = ids[smallest];

    adjacency_.resize(static_cast<std::size_t>(count_));
    for (std::size_t k = 0; k < present; ++k) {
      const Line& line = lines_[first + k];
      const VertexId id = ids[k];
      if (!InRange(id)) return Error(line.number, "a vertex id in " + IdRange(), Str(id));
      Adjacency& adj = adjacency_[Index(id)];
      if (adj.line != 0) {
        return Error(line.number, "one adjacency line per vertex",
                     "a second line for vertex " + Str(id) + " (the first is line " + Str(adj.line) + ")");
      }
      adj.line = line.number;
      for (std::size_t f = 1; f < fields[k].size(); ++f) {
        const std::string_view field = fields[k][f];
        const auto n = ParseInt(field);
        if (!n) return Error(line.number, "a neighbour id", Quote(field));
        if (!InRange(*n)) return Error(line.number, "a neighbour id in " + IdRange(), Str(*n));
        if (*n == id) {
          return Error(line.number, "neighbours of vertex " + Str(id) + " other than itself",
                       Str(id) + " (a self-loop)");
        }
        for (VertexId seen : adj.neighbours) {
          if (seen == *n) {
            return Error(line.number, "each neighbour of vertex " + Str(id) + " once",
                         Str(*n) + " twice");
          }
        }
        adj.neighbours.push_back(*n);
      }
    }

    for (std::int32_t i = 0; i < count_; ++i) {
      if (adjacency_[static_cast<std::size_t>(i)].line == 0) {
        return Error(end_of_file_line_, "an adjacency line for vertex " + Str(base_ + i),
                     "end of file after " + Str(static_cast<std::int64_t>(present)) + " adjacency lines");
      }
    }
    return Status::Ok();
  }

  // With the wrong number of lines, the count decides where the coordinate
  // block ends, and a line of the other block lands on the wrong side. When
  // the line at the boundary plainly belongs to the other block, blame it.
  Status CheckBlockBoundary(std::size_t first, std::size_t present) const {
    const std::size_t expected = static_cast<std::size_t>(count_);
    const auto id_at = [&](std::size_t k) { return ParseInt(Fields(lines_[k].text)[0]); };
    if (present < expected) {
      // The last "coordinate" line is really the adjacency line just before
      // the first adjacency line: a coordinate line is missing.
      const Line& last = lines_[first - 1];
      const auto swallowed = id_at(first - 1);
      const auto next = id_at(first);
      if (swallowed && next && std::int64_t{*swallowed} + 1 == *next) {
        return Error(last.number, "coordinate line " + Str(count_) + " of " + Str(count_),
                     "what looks like the adjacency line of vertex " + Str(*swallowed) + ": " + Quote(last.text) +
                         " (a coordinate line is missing, or the count on line " + Str(lines_[0].number) +
                         " is too big)");
      }
    }
    if (present > expected) {
      // The first "adjacency" line is an X;Y and the real adjacency block
      // starts after it, at id 0 or 1: a coordinate line too many.
      const Line& extra = lines_[first];
      const auto next = id_at(first + 1);
      if (Fields(extra.text).size() == 2 && next && (*next == 0 || *next == 1) && id_at(first) != next) {
        return Error(extra.number, Str(count_) + " coordinate lines (the count on line " + Str(lines_[0].number) + ")",
                     "one more: " + Quote(extra.text));
      }
    }
    return Status::Ok();
  }

  Status CheckTwoWay() const {
    // Reported in line order so the first complaint is the first offending line.
    std::vector<std::size_t> order(adjacency_.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(),
              [&](std::size_t a, std::size_t b) { return adjacency_[a].line < adjacency_[b].line; });
    for (std::size_t i : order) {
      const VertexId id = base_ + static_cast<VertexId>(i);
      for (VertexId n : adjacency_[i].neighbours) {
        const Adjacency& back = adjacency_[Index(n)];
        if (std::find(back.neighbours.begin(), back.neighbours.end(), id) == back.neighbours.end()) {
          return Error(adjacency_[i].line,
                       "vertex " + Str(n) + " to list " + Str(id) +
                           " back (lanes are two-way unless the lot sets one_way_lanes)",
                       "no " + Str(id) + " on line " + Str(back.line));
        }
      }
    }
    return Status::Ok();
  }

  bool InRange(VertexId id) const { return id >= base_ && std::int64_t{id} - base_ < count_; }
  std::size_t Index(VertexId id) const { return static_cast<std::size_t>(id - base_); }

  std::string_view file_name_;
  bool allow_one_way_;
  std::vector<Line> lines_;
  int end_of_file_line_ = 1;
  std::int32_t count_ = 0;
  VertexId base_ = 0;
  std::vector<Point> positions_;
  std::vector<Adjacency> adjacency_;  // by id - base_
};

}  // namespace

Result<GraphFile> ParseGraph(std::string_view text, std::string_view file_name, bool allow_one_way) {
  return GraphParser(text, file_name, allow_one_way).Parse();
}

Result<GraphFile> LoadGraphFile(const std::filesystem::path& path, bool allow_one_way) {
  VALET_ASSIGN_OR_RETURN(std::string text, ReadTextFile(path));
  return ParseGraph(text, path.string(), allow_one_way);
}

}  // namespace valet
