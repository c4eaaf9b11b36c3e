#include "client/corridor.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace valet::car {

double DistanceToSegment(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                         const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

bool InEdgeCorridor(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                    double max_deviation, double vertex_radius) {
  if ((p - a).norm() <= vertex_radius || (p - b).norm() <= vertex_radius) return true;
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  if (len2 == 0) return false;
  const double t = (p - a).dot(ab) / len2;
  // Beyond an end only the vertex radius counts (checked above): the lane
  // does not go on past its vertices.
  if (t < 0 || t > 1) return false;
  return (a + t * ab - p).norm() <= max_deviation;
}

double JumpLimit(double max_wheel_speed, double tick_s, std::uint64_t ticks) {
  return kJumpMargin * max_wheel_speed * tick_s * static_cast<double>(std::max<std::uint64_t>(ticks, 1)) +
         kJumpSlack;
}

std::vector<VertexId> NearestVertices(const LotMap& lot, const Eigen::Vector2d& p,
                                      std::size_t count) {
  std::vector<std::pair<double, VertexId>> by_distance;
  by_distance.reserve(lot.vertices.size());
  for (const auto& [id, v] : lot.vertices) by_distance.emplace_back((v.position - p).norm(), id);
  const std::size_t n = std::min(count, by_distance.size());
  std::partial_sort(by_distance.begin(), by_distance.begin() + static_cast<std::ptrdiff_t>(n),
                    by_distance.end());
  std::vector<VertexId> nearest;
  for (std::size_t i = 0; i < n; ++i) nearest.push_back(by_distance[i].second);
  return nearest;
}

std::string OffPath::Describe(const LotMap& lot) const {
  char text[200];
  int used = 0;
  const std::string where = to ? "edge " + std::to_string(from) + "->" + std::to_string(*to)
                               : "vertex " + std::to_string(from);
  if (cause == Cause::kPoseJump) {
    used = std::snprintf(text, sizeof text, "pose (%.1f, %.1f) jumped %.1f in one step (at most %.1f) on %s",
                         at.x(), at.y(), moved, limit, where.c_str());
  } else {
    used = std::snprintf(text, sizeof text, "pose (%.1f, %.1f) is %.1f from %s (allowed %.1f)",
                         at.x(), at.y(), deviation, where.c_str(), limit);
  }
  std::string out(text, static_cast<std::size_t>(std::clamp(used, 0, static_cast<int>(sizeof text) - 1)));
  std::string near;
  for (VertexId v : nearest) {
    const LotVertex* vertex = lot.Find(v);
    if (vertex == nullptr) continue;
    char one[32];
    std::snprintf(one, sizeof one, "%s%d (%.1f)", near.empty() ? "" : ", ", v,
                  (vertex->position - at).norm());
    near += one;
  }
  if (!near.empty()) out += "; nearest " + near;
  return out.substr(0, 199);
}

Result<CorridorWatch> CorridorWatch::Create(CorridorConfig c) {
  if (!(std::isfinite(c.tick_s) && c.tick_s > 0)) {
    return Status::InvalidArgument("corridor: tick_s must be > 0, got " + std::to_string(c.tick_s));
  }
  if (!(std::isfinite(c.hold_fraction) && c.hold_fraction >= 0)) {
    return Status::InvalidArgument("corridor: hold_fraction must be >= 0, got " +
                                   std::to_string(c.hold_fraction));
  }
  return CorridorWatch(c);
}

std::optional<OffPath> CorridorWatch::Check(const LotMap& lot, const Eigen::Vector2d& p,
                                            std::uint64_t sequence, VertexId from,
                                            std::optional<VertexId> to) {
  OffPath off;
  off.at = p;
  off.from = from;
  off.to = to;
  const std::optional<Eigen::Vector2d> last = last_;
  const std::uint64_t ticks = sequence > last_sequence_ ? sequence - last_sequence_ : 1;
  last_ = p;
  last_sequence_ = sequence;
  if (last) {
    off.moved = (p - *last).norm();
    off.limit = JumpLimit(lot.policy.max_wheel_speed, config_.tick_s, ticks);
    if (off.moved > off.limit) {
      off.cause = OffPath::Cause::kPoseJump;
      off.nearest = NearestVertices(lot, p);
      return off;
    }
  }
  const LotVertex* a = lot.Find(from);
  const LotVertex* b = to ? lot.Find(*to) : nullptr;
  if (a == nullptr || (to && b == nullptr)) {
    // A belief naming a vertex the map lacks is no belief: stop.
    off.cause = OffPath::Cause::kOutsideCorridor;
    off.nearest = NearestVertices(lot, p);
    return off;
  }
  const double radius = lot.policy.vertex_radius * (1 + config_.hold_fraction);
  if (b == nullptr) {
    // Standing, or just told to stop inside the vertex it is leaving (the
    // navigator's stop-right-here): the robot coasts for the tick already
    // commanded, at most one tick at the wheel limit, before it stands.
    const double coast = lot.policy.max_wheel_speed * config_.tick_s;
    off.deviation = (p - a->position).norm();
    off.limit = radius + coast;
    if (off.deviation <= off.limit) return std::nullopt;
  } else {
    if (InEdgeCorridor(p, a->position, b->position, lot.policy.max_deviation, radius)) {
      return std::nullopt;
    }
    const Eigen::Vector2d ab = b->position - a->position;
    const double t = ab.squaredNorm() > 0 ? (p - a->position).dot(ab) / ab.squaredNorm() : 0;
    off.deviation = DistanceToSegment(p, a->position, b->position);
    off.limit = t >= 0 && t <= 1 ? lot.policy.max_deviation : radius;
  }
  off.cause = OffPath::Cause::kOutsideCorridor;
  off.nearest = NearestVertices(lot, p);
  return off;
}

}  // namespace valet::car
