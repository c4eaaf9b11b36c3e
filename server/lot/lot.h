// The lot: the graph cars drive on, the role of each vertex, and the policy
// numbers of the lot file. Immutable once built; every other module (planner,
// ledger, manager) reads it and never changes it.
#ifndef VALET_SERVER_LOT_LOT_H_
#define VALET_SERVER_LOT_LOT_H_

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "common/status.h"
#include "server/domain/ids.h"

namespace valet {

// A vertex with kNone is a lane or an intersection: never a navigation target.
enum class Role { kNone, kDropoff, kPickup, kCharging, kParking };

std::string_view RoleName(Role role);  // "none","dropoff","pickup","charging","parking"
std::optional<Role> ParseRole(std::string_view name);

struct Point {
  double x = 0;
  double y = 0;
};

struct Vertex {
  VertexId id = 0;
  Point position;
  Role role = Role::kNone;
  std::vector<VertexId> neighbours;  // edges id → neighbour, in file order
};

struct Policy {                           // lot-file [policy] table
  double battery_low = 0.3;               // below this at drop-off → charging
  double battery_charged = 0.9;           // charging stops here
  double obstruction_timeout_s = 10.0;    // obstruction longer than this → ordered shutdown
  double heartbeat_timeout_s = 3.0;       // car silent longer → lost
  double vertex_radius = 4.0;             // sim units; a car occupies a vertex while within it
  double ir_obstruction_threshold = 4.0;  // IR reading below this = obstruction
  double max_wheel_speed = 20.0;          // units/s
  // sim units: how far a driving car's centre may stray from its lane (the
  // segment of the edge it drives) before it stops with OFF_PATH. 0 here
  // means "not set": Lot::Build makes it the vertex radius, so a lot
  // always has the number in force.
  double max_deviation = 0.0;
  bool one_way_lanes = false;             // allow one-sided adjacency in the graph
  // Pipelined path grants (server/ledger/rules.h, F1-F5): a path may be
  // granted behind cars driving away from its vertices on their own grants.
  // false: the whole-path rule (every vertex free or the car's own).
  bool pipelining = true;
};

class Lot {
 public:
  // Validates: at least one vertex, ids unique, neighbours exist, no self
  // loops, no neighbour listed twice, every edge listed from both ends unless
  // policy.one_way_lanes, and the policy numbers (see policy_rules.h).
  // Errors are INVALID_ARGUMENT naming the lot and the offending vertex.
  static Result<Lot> Build(std::string name, std::vector<Vertex> vertices, Policy policy);

  const std::string& name() const { return name_; }
  const std::vector<Vertex>& vertices() const { return vertices_; }  // sorted by id
  const Vertex* Find(VertexId id) const;  // nullptr when unknown; O(1)
  bool Contains(VertexId id) const { return Find(id) != nullptr; }
  bool Adjacent(VertexId from, VertexId to) const;  // edge from → to exists; O(degree)
  // Euclidean between positions; NaN when either id is unknown.
  double Distance(VertexId a, VertexId b) const;
  const Policy& policy() const { return policy_; }
  std::vector<VertexId> WithRole(Role role) const;  // sorted by id
  std::size_t edge_count() const { return edge_count_; }  // undirected (a one-way lane counts once)
  std::vector<std::vector<VertexId>> Components() const;  // weakly connected parts, largest first

  // Position of `id` in vertices(), or kNoIndex. O(1); lets algorithms keep
  // per-vertex state in flat arrays.
  static constexpr std::size_t kNoIndex = static_cast<std::size_t>(-1);
  std::size_t IndexOf(VertexId id) const;
  // Distinct vertices joined to `id` by an edge in either direction; 0 when unknown.
  std::size_t UndirectedDegree(VertexId id) const;
  // A vertex where three or more lanes meet.
  bool IsIntersection(VertexId id) const { return UndirectedDegree(id) >= 3; }

 private:
  Lot() = default;
  void BuildIndex();

  std::string name_;
  std::vector<Vertex> vertices_;
  Policy policy_;
  std::size_t edge_count_ = 0;
  std::vector<std::uint32_t> undirected_degree_;  // by index
  // Ids are usually contiguous (graph files, the generator): then a flat
  // table from id - first_id_ to index; otherwise a hash map.
  VertexId first_id_ = 0;
  std::vector<std::int32_t> dense_index_;
  std::unordered_map<VertexId, std::size_t> sparse_index_;
};

}  // namespace valet

#endif  // VALET_SERVER_LOT_LOT_H_
