// Plane geometry for the simulated arena (Enki conventions: cm, origin at a
// corner, y up, angles counter-clockwise from +x).
#ifndef VALET_SIM_ADAPTER_SIM_GEOMETRY_H_
#define VALET_SIM_ADAPTER_SIM_GEOMETRY_H_

#include <cmath>

namespace valet::sim {

struct Vec2 {
  double x = 0;
  double y = 0;
  friend Vec2 operator+(Vec2 a, Vec2 b) { return {a.x + b.x, a.y + b.y}; }
  friend Vec2 operator-(Vec2 a, Vec2 b) { return {a.x - b.x, a.y - b.y}; }
  friend Vec2 operator*(double k, Vec2 a) { return {k * a.x, k * a.y}; }
  bool operator==(const Vec2&) const = default;
};

inline double Dot(Vec2 a, Vec2 b) { return a.x * b.x + a.y * b.y; }
inline double Length(Vec2 a) { return std::hypot(a.x, a.y); }
inline Vec2 UnitAt(double angle_rad) { return {std::cos(angle_rad), std::sin(angle_rad)}; }

struct Pose2 {
  Vec2 position;
  double angle_rad = 0;
  bool operator==(const Pose2&) const = default;
};

}  // namespace valet::sim

#endif  // VALET_SIM_ADAPTER_SIM_GEOMETRY_H_
