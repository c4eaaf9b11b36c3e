#include "server/lot/lot.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <unordered_set>
#include <utility>

#include "server/lot/policy_rules.h"

namespace valet {
namespace {

// Contiguous-enough ids get a flat index table; the slack keeps a few holes
// from forcing the hash map.
constexpr std::size_t kDenseSlack = 1024;

std::string Id(VertexId id) { return std::to_string(id); }

class DisjointSets {
 public:
  explicit DisjointSets(std::size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0); }
  std::size_t Root(std::size_t i) {
    while (parent_[i] != i) {
      parent_[i] = parent_[parent_[i]];
      i = parent_[i];
    }
    return i;
  }
  void Join(std::size_t a, std::size_t b) {
    a = Root(a);
    b = Root(b);
    if (a != b) parent_[std::max(a, b)] = std::min(a, b);
  }

 private:
  std::vector<std::size_t> parent_;
};

}  // namespace

std::string_view RoleName(Role role) {
  switch (role) {
    case Role::kNone: return "none";
    case Role::kDropoff: return "dropoff";
    case Role::kPickup: return "pickup";
    case Role::kCharging: return "charging";
    case Role::kParking: return "parking";
  }
  return "unknown";
}

std::optional<Role> ParseRole(std::string_view name) {
  for (Role role : {Role::kNone, Role::kDropoff, Role::kPickup, Role::kCharging, Role::kParking}) {
    if (RoleName(role) == name) return role;
  }
  return std::nullopt;
}

Result<Lot> Lot::Build(std::string name, std::vector<Vertex> vertices, Policy policy) {
  const std::string where = "lot '" + name + "': ";
  FillPolicyDefaults(policy);
  if (Status s = ValidatePolicy(policy); !s.ok()) return s.WithContext(where + "policy");
  if (vertices.empty()) return Status::InvalidArgument(where + "a lot needs at least one vertex");

  Lot lot;
  lot.name_ = std::move(name);
  lot.policy_ = policy;
  lot.vertices_ = std::move(vertices);
  std::sort(lot.vertices_.begin(), lot.vertices_.end(),
            [](const Vertex& a, const Vertex& b) { return a.id < b.id; });
  for (std::size_t i = 1; i < lot.vertices_.size(); ++i) {
    if (lot.vertices_[i].id == lot.vertices_[i - 1].id) {
      return Status::InvalidArgument(where + "vertex id " + Id(lot.vertices_[i].id) + " appears twice");
    }
  }
  lot.BuildIndex();

  for (const Vertex& v : lot.vertices_) {
    std::unordered_set<VertexId> seen;
    for (VertexId n : v.neighbours) {
      if (n == v.id) return Status::InvalidArgument(where + "vertex " + Id(v.id) + " lists itself as a neighbour");
      if (!lot.Contains(n)) {
        return Status::InvalidArgument(where + "vertex " + Id(v.id) + " lists unknown neighbour " + Id(n));
      }
      if (!seen.insert(n).second) {
        return Status::InvalidArgument(where + "vertex " + Id(v.id) + " lists neighbour " + Id(n) + " twice");
      }
      if (!lot.policy_.one_way_lanes && !lot.Adjacent(n, v.id)) {
        return Status::InvalidArgument(where + "vertex " + Id(v.id) + " lists " + Id(n) + " but " + Id(n) +
                                       " does not list " + Id(v.id) + " (one_way_lanes is off)");
      }
    }
  }

  lot.undirected_degree_.assign(lot.vertices_.size(), 0);
  for (std::size_t i = 0; i < lot.vertices_.size(); ++i) {
    const Vertex& v = lot.vertices_[i];
    for (VertexId n : v.neighbours) {
      // Count each unordered pair once: from its smaller end, or from the
      // only end that lists it.
      if (v.id < n || !lot.Adjacent(n, v.id)) {
        ++lot.edge_count_;
        ++lot.undirected_degree_[i];
        ++lot.undirected_degree_[lot.IndexOf(n)];
      }
    }
  }
  return lot;
}

void Lot::BuildIndex() {
  first_id_ = vertices_.front().id;
  // Widened so that extreme ids cannot overflow the span.
  const std::int64_t span = std::int64_t{vertices_.back().id} - first_id_ + 1;
  if (static_cast<std::uint64_t>(span) <= 2 * vertices_.size() + kDenseSlack) {
    dense_index_.assign(static_cast<std::size_t>(span), -1);
    for (std::size_t i = 0; i < vertices_.size(); ++i) {
      dense_index_[static_cast<std::size_t>(vertices_[i].id - first_id_)] = static_cast<std::int32_t>(i);
    }
  } else {
    for (std::size_t i = 0; i < vertices_.size(); ++i) sparse_index_.emplace(vertices_[i].id, i);
  }
}

std::size_t Lot::IndexOf(VertexId id) const {
  if (!dense_index_.empty()) {
    const std::int64_t offset = std::int64_t{id} - first_id_;
    if (offset < 0 || offset >= static_cast<std::int64_t>(dense_index_.size())) return kNoIndex;
    const std::int32_t index = dense_index_[static_cast<std::size_t>(offset)];
    return index < 0 ? kNoIndex : static_cast<std::size_t>(index);
  }
  auto it = sparse_index_.find(id);
  return it == sparse_index_.end() ? kNoIndex : it->second;
}

const Vertex* Lot::Find(VertexId id) const {
  const std::size_t index = IndexOf(id);
  return index == kNoIndex ? nullptr : &vertices_[index];
}

bool Lot::Adjacent(VertexId from, VertexId to) const {
  const Vertex* v = Find(from);
  return v != nullptr && std::find(v->neighbours.begin(), v->neighbours.end(), to) != v->neighbours.end();
}

double Lot::Distance(VertexId a, VertexId b) const {
  const Vertex* va = Find(a);
  const Vertex* vb = Find(b);
  if (va == nullptr || vb == nullptr) return std::numeric_limits<double>::quiet_NaN();
  return std::hypot(va->position.x - vb->position.x, va->position.y - vb->position.y);
}

std::vector<VertexId> Lot::WithRole(Role role) const {
  std::vector<VertexId> ids;
  for (const Vertex& v : vertices_) {
    if (v.role == role) ids.push_back(v.id);
  }
  return ids;
}

std::size_t Lot::UndirectedDegree(VertexId id) const {
  const std::size_t index = IndexOf(id);
  return index == kNoIndex ? 0 : undirected_degree_[index];
}

std::vector<std::vector<VertexId>> Lot::Components() const {
  DisjointSets sets(vertices_.size());
  for (std::size_t i = 0; i < vertices_.size(); ++i) {
    for (VertexId n : vertices_[i].neighbours) sets.Join(i, IndexOf(n));
  }
  // Roots are the smallest index of their part, so parts come out ordered by
  // their smallest id before the stable sort by size.
  std::vector<std::vector<VertexId>> parts;
  std::vector<std::size_t> part_of_root(vertices_.size(), kNoIndex);
  for (std::size_t i = 0; i < vertices_.size(); ++i) {
    const std::size_t root = sets.Root(i);
    if (part_of_root[root] == kNoIndex) {
      part_of_root[root] = parts.size();
      parts.emplace_back();
    }
    parts[part_of_root[root]].push_back(vertices_[i].id);
  }
  std::stable_sort(parts.begin(), parts.end(),
                   [](const auto& a, const auto& b) { return a.size() > b.size(); });
  return parts;
}

}  // namespace valet
