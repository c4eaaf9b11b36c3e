#include "server/lot/corridor.h"

#include <algorithm>
#include <cmath>
#include <set>

namespace valet {

std::vector<VertexId> VerticesAt(const Lot& lot, Point p) {
  const Policy& policy = lot.policy();
  std::set<VertexId> at;
  for (const Vertex& v : lot.vertices()) {
    if (std::hypot(p.x - v.position.x, p.y - v.position.y) <= policy.vertex_radius) at.insert(v.id);
    for (VertexId n : v.neighbours) {
      const Vertex* w = lot.Find(n);
      if (w == nullptr) continue;
      const double dx = w->position.x - v.position.x;
      const double dy = w->position.y - v.position.y;
      const double len2 = dx * dx + dy * dy;
      if (len2 == 0) continue;
      const double t = ((p.x - v.position.x) * dx + (p.y - v.position.y) * dy) / len2;
      if (t < 0 || t > 1) continue;
      const double off = std::hypot(v.position.x + t * dx - p.x, v.position.y + t * dy - p.y);
      if (off <= policy.max_deviation) {
        at.insert(v.id);
        at.insert(n);
      }
    }
  }
  return {at.begin(), at.end()};
}

}  // namespace valet
