#include "sim_adapter/sim/ray_cast.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace valet::sim {

namespace {
constexpr double kMiss = std::numeric_limits<double>::infinity();
}

double RayToDisc(Vec2 origin, Vec2 dir, Vec2 centre, double radius) {
  const Vec2 f = origin - centre;
  const double c = Dot(f, f) - radius * radius;
  if (c <= 0) return 0;
  const double b = Dot(f, dir);
  const double disc = b * b - c;
  if (disc < 0) return kMiss;
  // Outside the disc both roots have the same sign; the nearer is -b - √disc.
  const double t = -b - std::sqrt(disc);
  return t >= 0 ? t : kMiss;
}

double RayToArenaWalls(Vec2 origin, Vec2 dir, double size) {
  if (origin.x < 0 || origin.y < 0 || origin.x > size || origin.y > size) return 0;
  double t = kMiss;
  if (dir.x > 0) t = std::min(t, (size - origin.x) / dir.x);
  if (dir.x < 0) t = std::min(t, -origin.x / dir.x);
  if (dir.y > 0) t = std::min(t, (size - origin.y) / dir.y);
  if (dir.y < 0) t = std::min(t, -origin.y / dir.y);
  return t;
}

}  // namespace valet::sim
