#include "server/lot/lot_file.h"

#include <algorithm>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include <toml++/toml.h>

#include "server/lot/graph_file.h"
#include "server/lot/policy_rules.h"
#include "server/lot/text_file.h"

namespace valet {
namespace {

constexpr std::string_view kTopLevelKeys[] = {"name", "graph", "roles", "policy"};

std::string_view TypeName(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::none: return "nothing";
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a float";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::date: return "a date";
    case toml::node_type::time: return "a time";
    case toml::node_type::date_time: return "a date-time";
  }
  return "an unknown value";
}

// toml++ iterates tables in key order; errors and "given two roles" should
// follow the order the author wrote.
std::vector<std::pair<const toml::key*, const toml::node*>> InFileOrder(const toml::table& table) {
  std::vector<std::pair<const toml::key*, const toml::node*>> entries;
  for (auto&& [key, node] : table) entries.emplace_back(&key, &node);
  std::stable_sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) {
    const auto& pa = a.first->source().begin;
    const auto& pb = b.first->source().begin;
    return pa.line != pb.line ? pa.line < pb.line : pa.column < pb.column;
  });
  return entries;
}

class LotFileReader {
 public:
  LotFileReader(const std::filesystem::path& path, const toml::table& root)
      : path_(path), file_(path.string()), root_(root) {}

  Result<Lot> Read() {
    VALET_RETURN_IF_ERROR(CheckTopLevelKeys());
    VALET_ASSIGN_OR_RETURN(std::string name, ReadName());
    VALET_ASSIGN_OR_RETURN(Policy policy, ReadPolicy());
    VALET_ASSIGN_OR_RETURN(std::vector<Vertex> vertices, ReadGraph(policy.one_way_lanes));
    VALET_RETURN_IF_ERROR(ApplyRoles(vertices));
    Result<Lot> lot = Lot::Build(std::move(name), std::move(vertices), policy);
    if (!lot.ok()) return lot.status().WithContext(file_);
    return lot;
  }

 private:
  Status Error(const toml::source_region& where, std::string_view what) const {
    std::string m = file_;
    if (where.begin.line > 0) m += ":" + std::to_string(where.begin.line);
    m += ": ";
    m += what;
    return Status::InvalidArgument(std::move(m));
  }

  Status CheckTopLevelKeys() const {
    for (auto [key_ptr, node] : InFileOrder(root_)) {
      const toml::key& key = *key_ptr;
      bool known = false;
      for (std::string_view k : kTopLevelKeys) known = known || key.str() == k;
      if (!known) {
        return Error(key.source(), "unknown key '" + std::string(key.str()) +
                                       "' (expected name, graph, roles or policy)");
      }
    }
    return Status::Ok();
  }

  Result<std::string> ReadName() const {
    const toml::node* node = root_.get("name");
    if (node == nullptr) return path_.stem().string();
    if (!node->is_string()) {
      return Error(node->source(), "key 'name': expected a string, found " + std::string(TypeName(*node)));
    }
    return std::string(node->as_string()->get());
  }

  Result<std::vector<Vertex>> ReadGraph(bool allow_one_way) const {
    const toml::node* node = root_.get("graph");
    if (node == nullptr) {
      return Error(toml::source_region{}, "missing key 'graph' (the graph file, relative to this file)");
    }
    if (!node->is_string()) {
      return Error(node->source(), "key 'graph': expected a string, found " + std::string(TypeName(*node)));
    }
    const std::filesystem::path graph_path = path_.parent_path() / node->as_string()->get();
    Result<GraphFile> graph = LoadGraphFile(graph_path, allow_one_way);
    if (!graph.ok()) {
      // A parse error already names the graph file and its line; a file that
      // cannot be read is a fault of this key.
      if (graph.status().code() == Code::kNotFound) {
        return Status(Code::kNotFound, file_ + ":" + std::to_string(node->source().begin.line) +
                                           ": key 'graph': " + graph.status().message());
      }
      return graph.status();
    }
    return std::move(graph->vertices);
  }

  Result<Policy> ReadPolicy() const {
    Policy policy;
    const toml::node* node = root_.get("policy");
    if (node == nullptr) return policy;
    const toml::table* table = node->as_table();
    if (table == nullptr) {
      return Error(node->source(), "key 'policy': expected a table, found " + std::string(TypeName(*node)));
    }
    toml::source_region battery_low_at = table->source();
    for (auto [key_ptr, value_ptr] : InFileOrder(*table)) {
      const toml::key& key = *key_ptr;
      const toml::node& value = *value_ptr;
      const std::string k(key.str());
      if (k == "one_way_lanes") {
        if (!value.is_boolean()) {
          return Error(value.source(), "[policy] one_way_lanes: expected a boolean, found " +
                                           std::string(TypeName(value)));
        }
        policy.one_way_lanes = value.as_boolean()->get();
        continue;
      }
      if (k == "pipelining") {
        if (!value.is_boolean()) {
          return Error(value.source(), "[policy] pipelining: expected a boolean, found " +
                                           std::string(TypeName(value)));
        }
        policy.pipelining = value.as_boolean()->get();
        continue;
      }
      const PolicyNumber* rule = FindPolicyNumber(k);
      if (rule == nullptr) return Error(key.source(), "[policy] unknown key '" + k + "'");
      if (!value.is_number()) {
        return Error(value.source(), "[policy] " + k + ": expected a number, found " + std::string(TypeName(value)));
      }
      const double number = value.is_integer() ? static_cast<double>(value.as_integer()->get())
                                               : value.as_floating_point()->get();
      if (Status s = CheckPolicyNumber(*rule, number); !s.ok()) {
        return Error(value.source(), "[policy] " + s.message());
      }
      policy.*rule->field = number;
      if (k == "battery_low") battery_low_at = key.source();
    }
    // Each number is in range by now; what is left is how they relate.
    FillPolicyDefaults(policy);
    if (Status s = ValidatePolicy(policy); !s.ok()) return Error(battery_low_at, "[policy] " + s.message());
    return policy;
  }

  Status ApplyRoles(std::vector<Vertex>& vertices) const {
    const toml::node* node = root_.get("roles");
    if (node == nullptr) return Status::Ok();
    const toml::table* table = node->as_table();
    if (table == nullptr) {
      return Error(node->source(), "key 'roles': expected a table, found " + std::string(TypeName(*node)));
    }
    std::unordered_map<VertexId, Vertex*> by_id;
    for (Vertex& v : vertices) by_id.emplace(v.id, &v);

    for (auto [key_ptr, value_ptr] : InFileOrder(*table)) {
      const toml::key& key = *key_ptr;
      const toml::node& value = *value_ptr;
      const std::string k(key.str());
      const std::optional<Role> role = ParseRole(k);
      if (!role || *role == Role::kNone) {
        return Error(key.source(), "[roles] unknown role '" + k + "' (expected dropoff, pickup, charging or parking)");
      }
      const toml::array* ids = value.as_array();
      if (ids == nullptr) {
        return Error(value.source(), "[roles] " + k + ": expected an array of vertex ids, found " +
                                         std::string(TypeName(value)));
      }
      for (const toml::node& element : *ids) {
        if (!element.is_integer()) {
          return Error(element.source(), "[roles] " + k + ": expected a vertex id, found " +
                                             std::string(TypeName(element)));
        }
        const std::int64_t id = element.as_integer()->get();
        auto it = id < std::numeric_limits<VertexId>::min() || id > std::numeric_limits<VertexId>::max()
                      ? by_id.end()
                      : by_id.find(static_cast<VertexId>(id));
        if (it == by_id.end()) {
          return Error(element.source(), "[roles] " + k + ": unknown vertex " + std::to_string(id) +
                                             " (not in the graph)");
        }
        Vertex& v = *it->second;
        if (v.role == *role) {
          return Error(element.source(), "[roles] " + k + ": vertex " + std::to_string(id) + " is listed twice");
        }
        if (v.role != Role::kNone) {
          return Error(element.source(), "[roles] vertex " + std::to_string(id) + " is given two roles, " +
                                             std::string(RoleName(v.role)) + " and " + k);
        }
        v.role = *role;
      }
    }
    return Status::Ok();
  }

  const std::filesystem::path& path_;
  const std::string file_;
  const toml::table& root_;
};

}  // namespace

Result<Lot> LoadLotFile(const std::filesystem::path& toml_path) {
  VALET_ASSIGN_OR_RETURN(std::string text, ReadTextFile(toml_path));
  return ParseLotFile(text, toml_path);
}

Result<Lot> ParseLotFile(std::string_view text, const std::filesystem::path& toml_path) {
  toml::table root;
  try {
    root = toml::parse(text, toml_path.string());
  } catch (const toml::parse_error& e) {
    // toml++ reports syntax errors by exception; the core returns them as values.
    std::ostringstream m;
    m << toml_path.string() << ":" << e.source().begin.line << ":" << e.source().begin.column << ": "
      << e.description();
    return Status::InvalidArgument(m.str());
  }
  return LotFileReader(toml_path, root).Read();
}

}  // namespace valet
