#include "bench/ledger/bench_routes.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <deque>
#include <limits>
#include <set>

namespace valet::bench {
namespace {

constexpr int kUnreached = -1;

// Hop-count BFS tree from `root`, by vertex index, to depth `max_depth`.
struct Tree {
  std::vector<int> depth;
  std::vector<std::size_t> parent;
  std::vector<std::size_t> branch;  // the root's neighbour the path leaves by
};

Tree Bfs(const Lot& lot, VertexId root, int max_depth) {
  const auto n = lot.vertices().size();
  Tree t{std::vector<int>(n, kUnreached), std::vector<std::size_t>(n, Lot::kNoIndex),
         std::vector<std::size_t>(n, Lot::kNoIndex)};
  const std::size_t r = lot.IndexOf(root);
  t.depth[r] = 0;
  std::deque<std::size_t> queue = {r};
  while (!queue.empty()) {
    const std::size_t u = queue.front();
    queue.pop_front();
    if (t.depth[u] >= max_depth) continue;
    for (VertexId next : lot.vertices()[u].neighbours) {
      const std::size_t v = lot.IndexOf(next);
      if (t.depth[v] != kUnreached) continue;
      t.depth[v] = t.depth[u] + 1;
      t.parent[v] = u;
      t.branch[v] = u == r ? v : t.branch[u];
      queue.push_back(v);
    }
  }
  return t;
}

// Root first, `to` last.
std::vector<std::size_t> TreePath(const Tree& t, std::size_t to) {
  std::vector<std::size_t> out;
  for (std::size_t v = to; v != Lot::kNoIndex; v = t.parent[v]) out.push_back(v);
  std::reverse(out.begin(), out.end());
  return out;
}

bool IsLeafTarget(const Lot& lot, const Vertex& v) {
  return v.role != Role::kNone && lot.UndirectedDegree(v.id) == 1;
}

std::vector<CarRoute> PickDisjoint(const Lot& lot, int cars, int length) {
  const auto& vs = lot.vertices();
  std::vector<bool> used(vs.size(), false);
  std::vector<CarRoute> out;
  const int tolerance = std::max(1, length / 10);
  // Spread homes over the lot rather than packing them at the low ids.
  const std::size_t stride = std::max<std::size_t>(1, vs.size() / (static_cast<std::size_t>(cars) * 4 + 1));
  for (std::size_t pass = 0; pass < stride && static_cast<int>(out.size()) < cars; ++pass) {
    for (std::size_t h = pass; h < vs.size() && static_cast<int>(out.size()) < cars; h += stride) {
      if (used[h]) continue;
      const Tree t = Bfs(lot, vs[h].id, length + tolerance);
      std::size_t best = Lot::kNoIndex;
      int best_gap = std::numeric_limits<int>::max();
      for (std::size_t v = 0; v < vs.size(); ++v) {
        if (v == h || used[v] || t.depth[v] == kUnreached || vs[v].role == Role::kNone) continue;
        const int gap = std::abs(t.depth[v] + 1 - length);
        if (gap >= best_gap || gap > tolerance) continue;
        const auto path = TreePath(t, v);
        if (std::any_of(path.begin(), path.end(), [&](std::size_t p) { return used[p]; })) continue;
        best = v;
        best_gap = gap;
        if (gap == 0) break;
      }
      if (best == Lot::kNoIndex) continue;
      CarRoute route{vs[h].id, {}};
      for (std::size_t p : TreePath(t, best)) {
        used[p] = true;
        route.path.push_back(vs[p].id);
      }
      out.push_back(std::move(route));
    }
  }
  return out;
}

// The vertex where three or more lanes meet nearest the lot's centre: paths
// through it from leaves in different directions are easy to find.
VertexId PickHub(const Lot& lot) {
  double cx = 0, cy = 0;
  for (const Vertex& v : lot.vertices()) {
    cx += v.position.x;
    cy += v.position.y;
  }
  cx /= static_cast<double>(lot.vertices().size());
  cy /= static_cast<double>(lot.vertices().size());
  VertexId hub = lot.vertices().front().id;
  double best = std::numeric_limits<double>::max();
  for (const Vertex& v : lot.vertices()) {
    if (v.role != Role::kNone || lot.UndirectedDegree(v.id) < 3) continue;
    const double d = std::hypot(v.position.x - cx, v.position.y - cy);
    if (d < best) {
      best = d;
      hub = v.id;
    }
  }
  return hub;
}

std::vector<CarRoute> PickShared(const Lot& lot, int cars, int length) {
  const auto& vs = lot.vertices();
  const VertexId hub = PickHub(lot);
  const Tree t = Bfs(lot, hub, length);
  std::vector<std::size_t> leaves;
  for (std::size_t v = 0; v < vs.size(); ++v) {
    if (t.depth[v] > 0 && IsLeafTarget(lot, vs[v])) leaves.push_back(v);
  }
  // Every leaf is one car's home or one car's target, never both and never
  // twice: a target is booked by at most one request or grant (rules.h R3),
  // so two cars with one target would refuse each other instead of queueing
  // at the hub.
  std::set<std::size_t> taken;
  std::vector<std::pair<std::size_t, std::size_t>> chosen;  // home, target
  const int tolerance = std::max(1, length / 10);
  for (int gap = 0; gap <= tolerance && static_cast<int>(chosen.size()) < cars; ++gap) {
    for (std::size_t a : leaves) {
      if (static_cast<int>(chosen.size()) >= cars) break;
      if (taken.count(a) > 0) continue;
      for (std::size_t b : leaves) {
        if (b == a || taken.count(b) > 0 || t.branch[a] == t.branch[b]) continue;
        if (std::abs(t.depth[a] + t.depth[b] + 1 - length) != gap) continue;
        taken.insert(a);
        taken.insert(b);
        chosen.emplace_back(a, b);
        break;
      }
    }
  }
  std::vector<CarRoute> out;
  for (const auto& [a, b] : chosen) {
    CarRoute route{vs[a].id, {}};
    auto up = TreePath(t, a);
    std::reverse(up.begin(), up.end());  // a … hub
    const auto down = TreePath(t, b);    // hub … b
    for (std::size_t p : up) route.path.push_back(vs[p].id);
    for (std::size_t i = 1; i < down.size(); ++i) route.path.push_back(vs[down[i]].id);
    out.push_back(std::move(route));
  }
  return out;
}

}  // namespace

std::string ContentionName(Contention c) { return c == Contention::kDisjoint ? "disjoint" : "shared"; }

std::vector<CarRoute> PickRoutes(const Lot& lot, int cars, int length, Contention contention) {
  return contention == Contention::kDisjoint ? PickDisjoint(lot, cars, length)
                                             : PickShared(lot, cars, length);
}

double MeanLength(const std::vector<CarRoute>& routes) {
  if (routes.empty()) return 0;
  double sum = 0;
  for (const CarRoute& r : routes) sum += static_cast<double>(r.path.size());
  return sum / static_cast<double>(routes.size());
}

}  // namespace valet::bench
