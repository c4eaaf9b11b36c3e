#include "server/lot/lot_writer.h"

#include <cassert>
#include <charconv>
#include <vector>

#include "server/lot/policy_rules.h"

namespace valet {
namespace {

constexpr std::size_t kIdsPerTomlLine = 16;

void AppendNumber(std::string& out, double value) {
  char buffer[32];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  assert(ec == std::errc());
  out.append(buffer, end);
}

// TOML basic string: only '"' and '\' need escaping in names we write; other
// control characters are replaced because they cannot appear in a lot name
// that came from a file.
std::string TomlString(std::string_view s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      out += ' ';
    } else {
      out += c;
    }
  }
  out += '"';
  return out;
}

}  // namespace

std::string FormatGraph(const Lot& lot) {
  const auto& vertices = lot.vertices();
  assert(vertices.front().id == 0 || vertices.front().id == 1);
  assert(vertices.back().id - vertices.front().id + 1 == static_cast<VertexId>(vertices.size()));
  std::string out = std::to_string(vertices.size()) + "\n";
  for (const Vertex& v : vertices) {
    AppendNumber(out, v.position.x);
    out += ';';
    AppendNumber(out, v.position.y);
    out += '\n';
  }
  for (const Vertex& v : vertices) {
    out += std::to_string(v.id);
    out += ';';
    for (VertexId n : v.neighbours) {
      out += std::to_string(n);
      out += ';';
    }
    out += '\n';
  }
  return out;
}

std::string FormatLotToml(const Lot& lot, std::string_view graph_file_name) {
  std::string out;
  out += "name = " + TomlString(lot.name()) + "\n";
  out += "graph = " + TomlString(graph_file_name) + "\n";
  out += "\n[roles]\n";
  for (Role role : {Role::kDropoff, Role::kPickup, Role::kCharging, Role::kParking}) {
    const std::vector<VertexId> ids = lot.WithRole(role);
    out += RoleName(role);
    out += " = [";
    for (std::size_t i = 0; i < ids.size(); ++i) {
      if (ids.size() > kIdsPerTomlLine && i % kIdsPerTomlLine == 0) out += "\n  ";
      out += std::to_string(ids[i]);
      if (i + 1 < ids.size()) out += ids.size() > kIdsPerTomlLine && (i + 1) % kIdsPerTomlLine == 0 ? "," : ", ";
    }
    if (ids.size() > kIdsPerTomlLine) out += ",\n";
    out += "]\n";
  }
  out += "\n[policy]\n";
  for (const PolicyNumber& rule : PolicyNumbers()) {
    // Left out while it is its default (the vertex radius): the file then
    // says "follows the radius", as a person writing it would.
    if (rule.field == &Policy::max_deviation &&
        lot.policy().max_deviation == lot.policy().vertex_radius) {
      continue;
    }
    out += rule.key;
    out += " = ";
    AppendNumber(out, lot.policy().*rule.field);
    out += '\n';
  }
  out += "one_way_lanes = ";
  out += lot.policy().one_way_lanes ? "true" : "false";
  out += '\n';
  // Written only when not its default, as max_deviation.
  if (!lot.policy().pipelining) out += "pipelining = false\n";
  return out;
}

}  // namespace valet
