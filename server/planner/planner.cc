#include "server/planner/planner.h"

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <queue>
#include <string>
#include <utility>

namespace valet {
namespace {

constexpr double kUnreached = std::numeric_limits<double>::infinity();
constexpr std::uint32_t kNoParent = std::numeric_limits<std::uint32_t>::max();

double Straight(const Point& a, const Point& b) { return std::hypot(a.x - b.x, a.y - b.y); }

// A* over vertex indices. Empty when `to` cannot be reached.
std::vector<VertexId> Search(const Lot& lot, std::size_t from, std::size_t to,
                             const std::unordered_set<VertexId>* avoid) {
  const auto& vertices = lot.vertices();
  const Point& goal = vertices[to].position;
  std::vector<double> cost(vertices.size(), kUnreached);
  std::vector<std::uint32_t> parent(vertices.size(), kNoParent);
  // The heuristic is consistent, so a vertex's first pop is its cheapest.
  std::vector<char> closed(vertices.size(), 0);
  using Entry = std::pair<double, std::uint32_t>;  // (cost + estimate, index)
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;

  cost[from] = 0;
  open.emplace(Straight(vertices[from].position, goal), static_cast<std::uint32_t>(from));
  while (!open.empty()) {
    const std::uint32_t index = open.top().second;
    open.pop();
    if (index == to) break;
    if (closed[index]) continue;
    closed[index] = 1;
    const Vertex& v = vertices[index];
    for (VertexId n : v.neighbours) {
      if (avoid != nullptr && avoid->count(n) != 0) continue;
      const std::size_t next = lot.IndexOf(n);
      if (closed[next]) continue;
      const double through = cost[index] + Straight(v.position, vertices[next].position);
      if (through < cost[next]) {
        cost[next] = through;
        parent[next] = index;
        open.emplace(through + Straight(vertices[next].position, goal), static_cast<std::uint32_t>(next));
      }
    }
  }
  if (parent[to] == kNoParent) return {};

  std::vector<VertexId> path;
  for (std::size_t i = to; i != kNoParent; i = parent[i]) path.push_back(vertices[i].id);
  return {path.rbegin(), path.rend()};
}

std::string Id(VertexId id) { return std::to_string(id); }

}  // namespace

Result<std::vector<VertexId>> PlanPath(const Lot& lot, VertexId from, VertexId to, const PlanOptions& options) {
  const std::size_t start = lot.IndexOf(from);
  if (start == Lot::kNoIndex) return Status::NotFound("PlanPath: unknown start vertex " + Id(from));
  const std::size_t goal = lot.IndexOf(to);
  if (goal == Lot::kNoIndex) return Status::NotFound("PlanPath: unknown target vertex " + Id(to));
  if (lot.vertices()[goal].role == Role::kNone) {
    return Status::InvalidArgument("PlanPath: vertex " + Id(to) + " is " +
                                   (lot.IsIntersection(to) ? "an intersection" : "a lane vertex") +
                                   "; targets must be dropoff/pickup/charging/parking");
  }
  if (from == to) return std::vector<VertexId>{from};

  const std::string trip = "PlanPath: no path from " + Id(from) + " to " + Id(to);
  if (options.avoid.count(to) != 0) {
    return Status::FailedPrecondition(trip + ": the target is among the " +
                                      std::to_string(options.avoid.size()) + " avoided vertices");
  }
  // The search ignores `from` being in the avoid set: it only filters vertices it enters.
  const std::unordered_set<VertexId>* avoid = options.avoid.empty() ? nullptr : &options.avoid;
  std::vector<VertexId> path = Search(lot, start, goal, avoid);
  if (!path.empty()) return path;
  if (avoid != nullptr && !Search(lot, start, goal, nullptr).empty()) {
    return Status::FailedPrecondition(trip + " avoiding " + std::to_string(options.avoid.size()) +
                                      " vertices (there is one without avoidance)");
  }
  return Status::FailedPrecondition(trip + " even without avoidance: the lot does not connect them" +
                                    (lot.policy().one_way_lanes ? " in this direction" : ""));
}

double PathLength(const Lot& lot, const std::vector<VertexId>& path) {
  double length = 0;
  for (std::size_t i = 1; i < path.size(); ++i) length += lot.Distance(path[i - 1], path[i]);
  return length;
}

}  // namespace valet
