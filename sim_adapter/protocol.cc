#include "sim_adapter/protocol.h"

#include <charconv>
#include <cmath>
#include <numbers>
#include <set>
#include <string>
#include <system_error>
#include <tuple>
#include <utility>

namespace valet::dss {
namespace {

constexpr std::string_view kPoseFields = "id x y angle ir_fl ir_ffl ir_ffr ir_fr";
constexpr std::string_view kSetFields = "id left right r g b";

bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

std::vector<std::string_view> SplitFields(std::string_view line) {
  std::vector<std::string_view> fields;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && IsSpace(line[i])) ++i;
    size_t start = i;
    while (i < line.size() && !IsSpace(line[i])) ++i;
    if (i > start) fields.push_back(line.substr(start, i - start));
  }
  return fields;
}

// The message's lines that hold at least one field, each already split.
std::vector<std::vector<std::string_view>> SplitLines(std::string_view message) {
  std::vector<std::vector<std::string_view>> lines;
  size_t start = 0;
  while (start <= message.size()) {
    size_t end = message.find('\n', start);
    if (end == std::string_view::npos) end = message.size();
    auto fields = SplitFields(message.substr(start, end - start));
    if (!fields.empty()) lines.push_back(std::move(fields));
    start = end + 1;
  }
  return lines;
}

std::string Quoted(std::string_view token) {
  // Bound the echo so a megabyte of garbage does not end up in a log line.
  constexpr size_t kMaxEcho = 40;
  std::string q = "\"";
  q += token.substr(0, kMaxEcho);
  if (token.size() > kMaxEcho) q += "...";
  q += "\"";
  return q;
}

Status FieldError(std::string_view where, std::string_view name, std::string_view token,
                  std::string_view problem) {
  return Status::InvalidArgument(std::string(where) + ": " + std::string(name) + " " +
                                 Quoted(token) + " " + std::string(problem));
}

Result<int> ParseNonNegativeInt(std::string_view where, std::string_view name,
                                std::string_view token) {
  int value = -1;
  auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (ec != std::errc() || ptr != token.data() + token.size() || value < 0) {
    return FieldError(where, name, token, "is not a non-negative integer");
  }
  return value;
}

// Accepts a leading '+', which from_chars alone does not.
bool ParseDouble(std::string_view token, double& value) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  return ec == std::errc() && ptr == token.data() + token.size();
}

Result<double> ParseFinite(std::string_view where, std::string_view name, std::string_view token) {
  double value = 0;
  if (!ParseDouble(token, value) || !std::isfinite(value)) {
    return FieldError(where, name, token, "is not a finite number");
  }
  return value;
}

Result<bool> ParseBit(std::string_view where, std::string_view name, std::string_view token) {
  if (token == "0") return false;
  if (token == "1") return true;
  return FieldError(where, name, token, "must be 0 or 1");
}

// One robot's worth of fields and where they came from ("poses line 3").
struct FieldGroup {
  std::string where;
  std::vector<std::string_view> fields;
};

// Splits a counted message (`poses N ...` or `set K ...`) into per-robot
// field groups, in either the one-line or the line-per-robot form.
Result<std::vector<FieldGroup>> SplitCounted(std::string_view message, std::string_view keyword,
                                             size_t fields_per_robot,
                                             std::string_view field_names) {
  const std::string kw(keyword);
  auto lines = SplitLines(message);
  if (lines.empty()) return Status::InvalidArgument(kw + ": empty message");
  const auto& header = lines[0];
  if (header[0] != keyword) {
    return Status::InvalidArgument("expected \"" + kw + "\", found " + Quoted(header[0]));
  }
  if (header.size() < 2) return Status::InvalidArgument(kw + ": missing robot count");
  int count = -1;
  auto [ptr, ec] = std::from_chars(header[1].data(), header[1].data() + header[1].size(), count);
  if (ec != std::errc() || ptr != header[1].data() + header[1].size() || count < 0 ||
      count > kMaxRobotsPerMessage) {
    return Status::InvalidArgument(kw + ": robot count " + Quoted(header[1]) +
                                   " is not an integer in 0.." +
                                   std::to_string(kMaxRobotsPerMessage));
  }
  const std::string head = kw + " " + std::to_string(count);
  const std::string per_robot = std::to_string(fields_per_robot) + " fields \"" +
                                std::string(field_names) + "\"";
  std::vector<FieldGroup> groups;
  groups.reserve(static_cast<size_t>(count));

  if (header.size() > 2 || count == 0) {  // the one-line form
    if (lines.size() > 1) {
      return Status::InvalidArgument(head + ": unexpected line 2 after a complete one-line message");
    }
    const size_t expected = static_cast<size_t>(count) * fields_per_robot;
    const size_t found = header.size() - 2;
    if (found != expected) {
      return Status::InvalidArgument(head + " on one line: expected " + std::to_string(expected) +
                                     " fields after the count (" + per_robot +
                                     " per robot), found " + std::to_string(found));
    }
    for (int r = 0; r < count; ++r) {
      auto first = header.begin() + 2 + static_cast<std::ptrdiff_t>(r * fields_per_robot);
      groups.push_back({kw + " robot " + std::to_string(r + 1),
                        {first, first + static_cast<std::ptrdiff_t>(fields_per_robot)}});
    }
    return groups;
  }

  const size_t body = lines.size() - 1;
  if (body < static_cast<size_t>(count)) {
    return Status::InvalidArgument(head + ": truncated, expected " + std::to_string(count) +
                                   " robot lines, found " + std::to_string(body));
  }
  if (body > static_cast<size_t>(count)) {
    return Status::InvalidArgument(head + ": expected " + std::to_string(count) +
                                   " robot lines, found " + std::to_string(body));
  }
  for (size_t i = 1; i < lines.size(); ++i) {
    std::string where = kw + " line " + std::to_string(i + 1);
    if (lines[i].size() != fields_per_robot) {
      return Status::InvalidArgument(where + ": expected " + per_robot + ", found " +
                                     std::to_string(lines[i].size()));
    }
    groups.push_back({std::move(where), lines[i]});
  }
  return groups;
}

Result<RobotPose> ParseRobotPose(const FieldGroup& g) {
  static constexpr std::array<std::string_view, 4> kIrNames = {"ir_fl", "ir_ffl", "ir_ffr",
                                                               "ir_fr"};
  RobotPose pose;
  VALET_ASSIGN_OR_RETURN(auto id, ParseNonNegativeInt(g.where, "id", g.fields[0]));
  pose.id = id;
  VALET_ASSIGN_OR_RETURN(auto x, ParseFinite(g.where, "x", g.fields[1]));
  VALET_ASSIGN_OR_RETURN(auto y, ParseFinite(g.where, "y", g.fields[2]));
  VALET_ASSIGN_OR_RETURN(auto angle, ParseFinite(g.where, "angle", g.fields[3]));
  pose.x = x;
  pose.y = y;
  pose.angle_rad = NormaliseAngle(angle);
  for (size_t s = 0; s < kIrNames.size(); ++s) {
    VALET_ASSIGN_OR_RETURN(auto ir, ParseFinite(g.where, kIrNames[s], g.fields[4 + s]));
    if (ir < 0 || ir > kIrRange) {
      return FieldError(g.where, kIrNames[s], g.fields[4 + s], "is outside 0..12");
    }
    pose.ir[s] = ir;
  }
  return pose;
}

Result<WheelCommand> ParseWheelCommand(const FieldGroup& g) {
  WheelCommand c;
  VALET_ASSIGN_OR_RETURN(auto id, ParseNonNegativeInt(g.where, "id", g.fields[0]));
  VALET_ASSIGN_OR_RETURN(auto left, ParseFinite(g.where, "left", g.fields[1]));
  VALET_ASSIGN_OR_RETURN(auto right, ParseFinite(g.where, "right", g.fields[2]));
  VALET_ASSIGN_OR_RETURN(auto r, ParseBit(g.where, "r", g.fields[3]));
  VALET_ASSIGN_OR_RETURN(auto gr, ParseBit(g.where, "g", g.fields[4]));
  VALET_ASSIGN_OR_RETURN(auto b, ParseBit(g.where, "b", g.fields[5]));
  c.id = id;
  c.left = left;
  c.right = right;
  c.leds = {r, gr, b};
  return c;
}

// A message that must be exactly one line of `expected` fields.
Result<std::vector<std::string_view>> SingleLine(std::string_view message,
                                                 std::string_view keyword, size_t expected,
                                                 std::string_view usage) {
  auto lines = SplitLines(message);
  const std::string kw(keyword);
  if (lines.empty()) return Status::InvalidArgument(kw + ": empty message");
  if (lines[0][0] != keyword) {
    return Status::InvalidArgument("expected \"" + kw + "\", found " + Quoted(lines[0][0]));
  }
  if (lines.size() > 1) return Status::InvalidArgument(kw + ": must be a single line");
  if (lines[0].size() != expected) {
    return Status::InvalidArgument(kw + ": expected \"" + std::string(usage) + "\" (" +
                                   std::to_string(expected) + " fields), found " +
                                   std::to_string(lines[0].size()) + " fields");
  }
  return std::move(lines[0]);
}

Result<PlaceCommand> ParsePlace(std::string_view message) {
  VALET_ASSIGN_OR_RETURN(auto f, SingleLine(message, "place", 5, "place ID X Y ANGLE"));
  PlaceCommand p;
  VALET_ASSIGN_OR_RETURN(auto id, ParseNonNegativeInt("place", "ID", f[1]));
  VALET_ASSIGN_OR_RETURN(auto x, ParseFinite("place", "X", f[2]));
  VALET_ASSIGN_OR_RETURN(auto y, ParseFinite("place", "Y", f[3]));
  VALET_ASSIGN_OR_RETURN(auto a, ParseFinite("place", "ANGLE", f[4]));
  p.id = id;
  p.x = x;
  p.y = y;
  p.angle_rad = NormaliseAngle(a);
  return p;
}

Result<ObstacleCommand> ParseObstacle(std::string_view message) {
  auto lines = SplitLines(message);
  if (lines.size() == 1 && lines[0].size() == 2 && lines[0][0] == "obstacle" &&
      lines[0][1] == "off") {
    return ObstacleCommand{};
  }
  VALET_ASSIGN_OR_RETURN(auto f,
                         SingleLine(message, "obstacle", 3, "obstacle X Y\" or \"obstacle off"));
  VALET_ASSIGN_OR_RETURN(auto x, ParseFinite("obstacle", "X", f[1]));
  VALET_ASSIGN_OR_RETURN(auto y, ParseFinite("obstacle", "Y", f[2]));
  return ObstacleCommand{true, x, y};
}

template <typename T>
Result<ClientMessage> ParseBare(std::string_view message, std::string_view keyword) {
  VALET_RETURN_IF_ERROR(SingleLine(message, keyword, 1, keyword).status());
  return ClientMessage{T{}};
}

std::string_view FirstField(std::string_view message) {
  auto lines = SplitLines(message);
  return lines.empty() ? std::string_view() : lines[0][0];
}

void AppendNumber(std::string& out, double value) {
  char buf[64];
  auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, value);
  (void)ec;  // 64 bytes always hold the shortest form of a double
  out.push_back(' ');
  out.append(buf, ptr);
}

void AppendInt(std::string& out, int64_t value) {
  out.push_back(' ');
  out += std::to_string(value);
}

}  // namespace

const RobotPose* Poses::Find(int id) const {
  for (const auto& r : robots) {
    if (r.id == id) return &r;
  }
  return nullptr;
}

double NormaliseAngle(double angle_rad) {
  constexpr double kTwoPi = 2 * std::numbers::pi;
  double a = std::fmod(angle_rad, kTwoPi);
  if (a < 0) a += kTwoPi;
  // fmod of a tiny negative angle plus 2π can round up to exactly 2π.
  if (a >= kTwoPi) a = 0;
  return a + 0.0;  // turns -0 into +0
}

Result<Poses> ParsePoses(std::string_view message) {
  VALET_ASSIGN_OR_RETURN(auto groups, SplitCounted(message, "poses", 8, kPoseFields));
  Poses poses;
  std::set<int> seen;
  for (const auto& g : groups) {
    VALET_ASSIGN_OR_RETURN(auto pose, ParseRobotPose(g));
    if (!seen.insert(pose.id).second) {
      return Status::InvalidArgument(g.where + ": duplicate robot id " + std::to_string(pose.id));
    }
    poses.robots.push_back(pose);
  }
  return poses;
}

Result<SetCommand> ParseSet(std::string_view message) {
  VALET_ASSIGN_OR_RETURN(auto groups, SplitCounted(message, "set", 6, kSetFields));
  SetCommand set;
  std::set<int> seen;
  for (const auto& g : groups) {
    VALET_ASSIGN_OR_RETURN(auto c, ParseWheelCommand(g));
    if (!seen.insert(c.id).second) {
      return Status::InvalidArgument(g.where + ": duplicate robot id " + std::to_string(c.id));
    }
    set.commands.push_back(c);
  }
  return set;
}

Result<StatsReport> ParseStats(std::string_view message) {
  VALET_ASSIGN_OR_RETURN(
      auto f, SingleLine(message, "stats", 7, "stats min_distance D contacts C ticks T"));
  const auto& v = f;
  if (v[1] != "min_distance" || v[3] != "contacts" || v[5] != "ticks") {
    return Status::InvalidArgument(
        "stats: expected \"stats min_distance D contacts C ticks T\"");
  }
  StatsReport s;
  // +inf is legitimate here: no pair of robots has been measured.
  if (!ParseDouble(v[2], s.min_distance) || std::isnan(s.min_distance) || s.min_distance < 0) {
    return FieldError("stats", "min_distance", v[2], "is not a non-negative number");
  }
  for (auto [token, out, name] : {std::tuple{v[4], &s.contacts, "contacts"},
                                  std::tuple{v[6], &s.ticks, "ticks"}}) {
    auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), *out);
    if (ec != std::errc() || ptr != token.data() + token.size() || *out < 0) {
      return FieldError("stats", name, token, "is not a non-negative integer");
    }
  }
  return s;
}

Result<ServerMessage> ParseServerMessage(std::string_view message) {
  const std::string_view kind = FirstField(message);
  if (kind == "poses") {
    VALET_ASSIGN_OR_RETURN(auto p, ParsePoses(message));
    return ServerMessage{std::move(p)};
  }
  if (kind == "stats") {
    VALET_ASSIGN_OR_RETURN(auto s, ParseStats(message));
    return ServerMessage{s};
  }
  if (kind.empty()) return Status::InvalidArgument("empty message");
  return Status::InvalidArgument("unknown message " + Quoted(kind) +
                                 " (expected \"poses\" or \"stats\")");
}

Result<ClientMessage> ParseClientMessage(std::string_view message) {
  const std::string_view kind = FirstField(message);
  if (kind == "set") {
    VALET_ASSIGN_OR_RETURN(auto s, ParseSet(message));
    return ClientMessage{std::move(s)};
  }
  if (kind == "place") {
    VALET_ASSIGN_OR_RETURN(auto p, ParsePlace(message));
    return ClientMessage{p};
  }
  if (kind == "obstacle") {
    VALET_ASSIGN_OR_RETURN(auto o, ParseObstacle(message));
    return ClientMessage{o};
  }
  if (kind == "pause") return ParseBare<PauseCommand>(message, "pause");
  if (kind == "resume") return ParseBare<ResumeCommand>(message, "resume");
  if (kind == "stats") return ParseBare<StatsRequest>(message, "stats");
  if (kind.empty()) return Status::InvalidArgument("empty message");
  return Status::InvalidArgument(
      "unknown command " + Quoted(kind) +
      " (expected set, or one of the extensions place, obstacle, pause, resume, stats)");
}

std::string FormatPoses(const Poses& poses) {
  std::string out = "poses";
  AppendInt(out, static_cast<int64_t>(poses.robots.size()));
  for (const auto& r : poses.robots) {
    AppendInt(out, r.id);
    AppendNumber(out, r.x);
    AppendNumber(out, r.y);
    AppendNumber(out, r.angle_rad);
    for (double ir : r.ir) AppendNumber(out, ir);
  }
  out.push_back('\n');
  return out;
}

std::string FormatSet(const SetCommand& set) {
  std::string out = "set";
  AppendInt(out, static_cast<int64_t>(set.commands.size()));
  for (const auto& c : set.commands) {
    AppendInt(out, c.id);
    AppendNumber(out, c.left);
    AppendNumber(out, c.right);
    AppendInt(out, c.leds.red);
    AppendInt(out, c.leds.green);
    AppendInt(out, c.leds.blue);
  }
  out.push_back('\n');
  return out;
}

std::string FormatStats(const StatsReport& stats) {
  std::string out = "stats min_distance";
  AppendNumber(out, stats.min_distance);
  out += " contacts";
  AppendInt(out, stats.contacts);
  out += " ticks";
  AppendInt(out, stats.ticks);
  out.push_back('\n');
  return out;
}

std::string FormatClientMessage(const ClientMessage& message) {
  struct Visitor {
    std::string operator()(const SetCommand& s) const { return FormatSet(s); }
    std::string operator()(const PlaceCommand& p) const {
      std::string out = "place";
      AppendInt(out, p.id);
      AppendNumber(out, p.x);
      AppendNumber(out, p.y);
      AppendNumber(out, p.angle_rad);
      return out + "\n";
    }
    std::string operator()(const ObstacleCommand& o) const {
      if (!o.present) return "obstacle off\n";
      std::string out = "obstacle";
      AppendNumber(out, o.x);
      AppendNumber(out, o.y);
      return out + "\n";
    }
    std::string operator()(const PauseCommand&) const { return "pause\n"; }
    std::string operator()(const ResumeCommand&) const { return "resume\n"; }
    std::string operator()(const StatsRequest&) const { return "stats\n"; }
  };
  return std::visit(Visitor{}, message);
}

}  // namespace valet::dss
