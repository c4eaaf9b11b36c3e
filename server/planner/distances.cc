#include "server/planner/distances.h"

#include <cmath>
#include <cstdint>
#include <functional>
#include <queue>
#include <utility>

namespace valet {

std::vector<double> DistancesTo(const Lot& lot, VertexId to,
                                const std::unordered_set<VertexId>& impassable) {
  const auto& vertices = lot.vertices();
  const std::size_t n = vertices.size();
  // In-edges: a one-way lane is driven from its tail, so the search from the
  // target walks edges backwards.
  std::vector<std::vector<std::uint32_t>> into(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (VertexId next : vertices[i].neighbours) {
      into[lot.IndexOf(next)].push_back(static_cast<std::uint32_t>(i));
    }
  }
  std::vector<double> distance(n, kNoRoute);
  const std::size_t goal = lot.IndexOf(to);
  using Entry = std::pair<double, std::uint32_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  distance[goal] = 0;
  open.emplace(0.0, static_cast<std::uint32_t>(goal));
  while (!open.empty()) {
    const auto [d, index] = open.top();
    open.pop();
    if (d > distance[index]) continue;
    // A vertex someone stands on is reached (a car there starts from it) but
    // not passed through on the way to the vertices behind it.
    if (index != goal && impassable.count(vertices[index].id) != 0) continue;
    const Point& here = vertices[index].position;
    for (std::uint32_t from : into[index]) {
      const Point& there = vertices[from].position;
      const double through = d + std::hypot(here.x - there.x, here.y - there.y);
      if (through < distance[from]) {
        distance[from] = through;
        open.emplace(through, from);
      }
    }
  }
  return distance;
}

}  // namespace valet
