#include "sim_adapter/sim/world.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <utility>

#include "sim_adapter/sim/ray_cast.h"

namespace valet::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180;
constexpr std::array<double, 4> kIrOffsets = {45 * kDeg, 18 * kDeg, -18 * kDeg, -45 * kDeg};
// Enough for the densest packing a 100×100 arena of e-pucks reaches in tests;
// resolution stops early once nothing overlaps.
constexpr int kMaxResolveIterations = 50;

std::string Num(double v) { return std::to_string(v); }

}  // namespace

Result<World> World::Create(WorldConfig config, const std::vector<Pose2>& spawn) {
  auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  if (!positive(config.arena_size) || !positive(config.robot_radius) ||
      !positive(config.wheel_base) || !positive(config.max_speed) || !positive(config.ir_range) ||
      !std::isfinite(config.watchdog_s) || config.watchdog_s < 0) {
    return Status::InvalidArgument(
        "World: arena_size, robot_radius, wheel_base, max_speed and ir_range must be positive "
        "and watchdog_s >= 0");
  }
  if (2 * config.robot_radius >= config.arena_size) {
    return Status::InvalidArgument("World: a robot of radius " + Num(config.robot_radius) +
                                   " does not fit in an arena of " + Num(config.arena_size));
  }
  std::vector<RobotState> robots;
  for (size_t i = 0; i < spawn.size(); ++i) {
    RobotState r;
    r.pose = {spawn[i].position, dss::NormaliseAngle(spawn[i].angle_rad)};
    robots.push_back(r);
  }
  World world(config, std::move(robots));
  for (size_t i = 0; i < spawn.size(); ++i) {
    if (!world.Fits(spawn[i].position) || !std::isfinite(spawn[i].angle_rad)) {
      return Status::InvalidArgument("World: robot " + std::to_string(i) + " at (" +
                                     Num(spawn[i].position.x) + ", " + Num(spawn[i].position.y) +
                                     ") does not fit in the arena");
    }
  }
  return world;
}

World::World(WorldConfig config, std::vector<RobotState> robots)
    : config_(config),
      robots_(std::move(robots)),
      pair_touch_(robots_.size() * robots_.size()),
      pair_touch_before_(robots_.size() * robots_.size()),
      wall_touch_(robots_.size()),
      wall_touch_before_(robots_.size()),
      obstruction_touch_(robots_.size()),
      obstruction_touch_before_(robots_.size()) {}

bool World::Fits(Vec2 c) const {
  const double r = config_.robot_radius;
  const double max = config_.arena_size - r;
  return std::isfinite(c.x) && std::isfinite(c.y) && c.x >= r && c.x <= max && c.y >= r &&
         c.y <= max;
}

Status World::Command(const dss::WheelCommand& command) {
  if (command.id < 0 || command.id >= robot_count()) {
    return Status::NotFound("no robot " + std::to_string(command.id) + " (robots are 0.." +
                            std::to_string(robot_count() - 1) + ")");
  }
  RobotState& r = robots_[static_cast<size_t>(command.id)];
  r.left = std::clamp(command.left, -config_.max_speed, config_.max_speed);
  r.right = std::clamp(command.right, -config_.max_speed, config_.max_speed);
  r.leds = command.leds;
  r.since_command_s = 0;
  return Status::Ok();
}

Status World::Place(int id, Pose2 pose) {
  if (id < 0 || id >= robot_count()) {
    return Status::NotFound("no robot " + std::to_string(id) + " (robots are 0.." +
                            std::to_string(robot_count() - 1) + ")");
  }
  if (!Fits(pose.position) || !std::isfinite(pose.angle_rad)) {
    return Status::InvalidArgument("(" + Num(pose.position.x) + ", " + Num(pose.position.y) +
                                   ") is not a place in the arena for a robot");
  }
  robots_[static_cast<size_t>(id)].pose = {pose.position, dss::NormaliseAngle(pose.angle_rad)};
  return Status::Ok();
}

Status World::SetObstruction(std::optional<Vec2> centre) {
  if (centre && !Fits(*centre)) {
    return Status::InvalidArgument("(" + Num(centre->x) + ", " + Num(centre->y) +
                                   ") is not a place in the arena for the obstruction robot");
  }
  obstruction_ = centre;
  return Status::Ok();
}

void World::Step(double dt_s) {
  if (!(dt_s > 0)) return;
  for (auto& r : robots_) {
    r.since_command_s += dt_s;
    if (config_.watchdog_s > 0 && r.since_command_s >= config_.watchdog_s) {
      r.left = 0;  // the on-board safety stop
      r.right = 0;
    }
  }
  std::fill(pair_touch_.begin(), pair_touch_.end(), false);
  std::fill(wall_touch_.begin(), wall_touch_.end(), false);
  std::fill(obstruction_touch_.begin(), obstruction_touch_.end(), false);
  const int substeps = std::max(1, static_cast<int>(std::ceil(dt_s / kSubstepS - 1e-9)));
  const double h = dt_s / substeps;
  for (int s = 0; s < substeps; ++s) {
    Integrate(h);
    ResolveContacts();
  }
  CountContactOnsets();
  UpdateMinDistance();
  ++stats_.ticks;
}

void World::Integrate(double h) {
  for (auto& r : robots_) {
    const double v = (r.left + r.right) / 2;
    const double w = (r.right - r.left) / config_.wheel_base;
    const double a = r.pose.angle_rad;
    if (std::abs(w) < 1e-12) {
      r.pose.position = r.pose.position + (v * h) * UnitAt(a);
    } else {
      // Exact arc: the robot turns about a point v/ω to its left.
      const double k = v / w;
      r.pose.position.x += k * (std::sin(a + w * h) - std::sin(a));
      r.pose.position.y -= k * (std::cos(a + w * h) - std::cos(a));
    }
    r.pose.angle_rad = dss::NormaliseAngle(a + w * h);
  }
}

void World::ResolveContacts() {
  const double r = config_.robot_radius;
  const double contact = 2 * r;
  const double lo = r;
  const double hi = config_.arena_size - r;
  const size_t n = robots_.size();
  for (int iter = 0; iter < kMaxResolveIterations; ++iter) {
    bool moved = false;
    for (size_t i = 0; i < n; ++i) {
      for (size_t j = i + 1; j < n; ++j) {
        Vec2& a = robots_[i].pose.position;
        Vec2& b = robots_[j].pose.position;
        const Vec2 d = b - a;
        const double dist = Length(d);
        if (dist >= contact) continue;
        pair_touch_[PairIndex(i, j)] = true;
        if (contact - dist <= kOverlapTolerance / 2) continue;
        // Coincident centres have no normal; pick one that does not depend on
        // anything but the ids, to stay deterministic.
        const Vec2 normal = dist > 1e-12 ? (1 / dist) * d : Vec2{1, 0};
        const double push = (contact - dist) / 2;
        a = a - push * normal;
        b = b + push * normal;
        moved = true;
      }
    }
    for (size_t i = 0; i < n; ++i) {
      Vec2& p = robots_[i].pose.position;
      if (obstruction_) {
        const Vec2 d = p - *obstruction_;
        const double dist = Length(d);
        if (dist < contact) {
          obstruction_touch_[i] = true;
          if (contact - dist > kOverlapTolerance / 2) {
            const Vec2 normal = dist > 1e-12 ? (1 / dist) * d : Vec2{1, 0};
            p = *obstruction_ + contact * normal;
            moved = true;
          }
        }
      }
      const Vec2 clamped = {std::clamp(p.x, lo, hi), std::clamp(p.y, lo, hi)};
      if (clamped.x != p.x || clamped.y != p.y) {
        p = clamped;
        moved = true;
      }
      if (p.x <= lo || p.x >= hi || p.y <= lo || p.y >= hi) wall_touch_[i] = true;
    }
    if (!moved) break;
  }
}

void World::CountContactOnsets() {
  const size_t n = robots_.size();
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = i + 1; j < n; ++j) {
      if (pair_touch_[PairIndex(i, j)] && !pair_touch_before_[PairIndex(i, j)]) ++stats_.contacts;
    }
    if (wall_touch_[i] && !wall_touch_before_[i]) ++stats_.contacts;
    if (obstruction_touch_[i] && !obstruction_touch_before_[i]) ++stats_.contacts;
  }
  pair_touch_before_ = pair_touch_;
  wall_touch_before_ = wall_touch_;
  obstruction_touch_before_ = obstruction_touch_;
}

void World::UpdateMinDistance() {
  for (size_t i = 0; i < robots_.size(); ++i) {
    for (size_t j = i + 1; j < robots_.size(); ++j) {
      stats_.min_distance = std::min(
          stats_.min_distance, Length(robots_[j].pose.position - robots_[i].pose.position));
    }
  }
}

dss::IrReadings World::Ir(int id) const {
  const RobotState& self = robots_[static_cast<size_t>(id)];
  dss::IrReadings out;
  for (size_t s = 0; s < kIrOffsets.size(); ++s) {
    const Vec2 dir = UnitAt(self.pose.angle_rad + kIrOffsets[s]);
    const Vec2 origin = self.pose.position + config_.robot_radius * dir;
    double d = RayToArenaWalls(origin, dir, config_.arena_size);
    for (size_t j = 0; j < robots_.size(); ++j) {
      if (static_cast<int>(j) == id) continue;
      d = std::min(d, RayToDisc(origin, dir, robots_[j].pose.position, config_.robot_radius));
    }
    if (obstruction_) {
      d = std::min(d, RayToDisc(origin, dir, *obstruction_, config_.robot_radius));
    }
    out[s] = std::clamp(d, 0.0, config_.ir_range);
  }
  return out;
}

dss::Poses World::Poses() const {
  dss::Poses poses;
  poses.robots.reserve(robots_.size());
  for (int i = 0; i < robot_count(); ++i) {
    const RobotState& r = robots_[static_cast<size_t>(i)];
    poses.robots.push_back({i, r.pose.position.x, r.pose.position.y, r.pose.angle_rad, Ir(i)});
  }
  return poses;
}

}  // namespace valet::sim
