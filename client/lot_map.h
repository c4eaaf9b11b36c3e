// What a car knows of its lot: where each vertex is, which ones charge, and
// the policy numbers. Filled from the server at start (never from flags), so
// every car of a lot agrees with the server on radius and thresholds.
#ifndef VALET_CLIENT_LOT_MAP_H_
#define VALET_CLIENT_LOT_MAP_H_

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <optional>

namespace valet::car {

using VertexId = std::int32_t;

struct LotPolicy {
  double battery_charged = 0.9;          // fraction 0..1: charging stops here
  double obstruction_timeout_s = 10;     // an obstruction this long is critical
  double vertex_radius = 4;              // sim units
  double ir_obstruction_threshold = 4;   // IR reading below this is an obstruction
  double max_wheel_speed = 20;           // sim units per second
  double max_deviation = 4;              // sim units from the lane before OFF_PATH
};

struct LotVertex {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  bool charging = false;
};

struct LotMap {
  std::map<VertexId, LotVertex> vertices;
  LotPolicy policy;

  const LotVertex* Find(VertexId id) const {
    auto it = vertices.find(id);
    return it == vertices.end() ? nullptr : &it->second;
  }
  // The nearest vertex whose radius contains `position`, if any.
  std::optional<VertexId> StandingOn(const Eigen::Vector2d& position) const {
    std::optional<VertexId> best;
    double best_distance = policy.vertex_radius;
    for (const auto& [id, v] : vertices) {
      const double d = (v.position - position).norm();
      if (d <= best_distance) {
        best = id;
        best_distance = d;
      }
    }
    return best;
  }
};

}  // namespace valet::car

#endif  // VALET_CLIENT_LOT_MAP_H_
