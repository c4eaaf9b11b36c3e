#include "client/law_trial.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

#include "client/corridor.h"
#include "sim_adapter/sim/world.h"

namespace valet::car {
namespace {

constexpr double kTickS = 0.1;  // dss sends poses every 100 ms

}  // namespace

TrialResult RunTrial(const ControlLaw& law, const LotMap& lot, const std::vector<VertexId>& path,
                     double start_heading_rad, double time_limit_s) {
  TrialResult result;
  const Eigen::Vector2d start = lot.Find(path.front())->position;
  auto world = sim::World::Create(sim::WorldConfig{.max_speed = lot.policy.max_wheel_speed},
                                  {sim::Pose2{{start.x(), start.y()}, start_heading_rad}});
  assert(world.ok());
  Navigator nav(&lot);
  if (!nav.StandOn(path.front()).ok() || !nav.Follow(1, path).ok()) return result;
  auto corridor = CorridorWatch::Create({.tick_s = kTickS, .hold_fraction = kReleaseMarginFraction});
  assert(corridor.ok());
  std::uint64_t sequence = 0;
  double cross_sum = 0;
  int samples = 0;
  std::vector<VertexId> released;
  for (double t = 0; t <= time_limit_s; t += kTickS) {
    const sim::Pose2 pose = world->robot(0).pose;
    const Eigen::Vector2d at(pose.position.x, pose.position.y);
    if (corridor->Check(lot, at, ++sequence, nav.last_vertex(), nav.next_vertex())) {
      ++result.off_path_ticks;
    }
    const NavTick tick = nav.Tick(at);
    for (const NavEvent& e : tick.events) {
      result.events.push_back(e);
      if (e.kind == NavEvent::Kind::kDeparted) released.push_back(e.vertex);
      if (e.kind == NavEvent::Kind::kGrantDone) {
        result.reached = true;
        result.time_s = t;
        result.final_error = (lot.Find(e.vertex)->position - at).norm();
      }
    }
    for (VertexId v : released) {
      if ((lot.Find(v)->position - at).norm() <= lot.policy.vertex_radius) ++result.reentries;
    }
    if (result.reached) break;
    WheelSpeeds wheels;
    if (tick.steer) {
      wheels = law.Step(at, pose.angle_rad, *tick.steer);
      // Off the path: the distance to the nearest segment of the polyline,
      // so cutting a corner inside a vertex's radius counts for what it is.
      double cross = std::numeric_limits<double>::infinity();
      for (std::size_t i = 0; i + 1 < path.size(); ++i) {
        cross = std::min(cross, DistanceToSegment(at, lot.Find(path[i])->position,
                                                  lot.Find(path[i + 1])->position));
      }
      cross_sum += cross;
      ++samples;
      result.max_cross_track = std::max(result.max_cross_track, cross);
    }
    (void)world->Command({0, wheels.left_per_s, wheels.right_per_s, {}});
    world->Step(kTickS);
    const sim::Pose2 after = world->robot(0).pose;
    const Eigen::Vector2d moved(after.position.x - at.x(), after.position.y - at.y());
    const Eigen::Vector2d facing(std::cos(pose.angle_rad), std::sin(pose.angle_rad));
    if (moved.dot(facing) < 0) result.reverse_distance += moved.norm();
  }
  result.mean_cross_track = samples > 0 ? cross_sum / samples : 0;
  return result;
}

LotMap Seed16Map() {
  LotMap lot;
  for (int i = 0; i < 16; ++i) {
    const double x = 20.0 * (1 + i % 4);
    const double y = 20.0 * (1 + i / 4);
    lot.vertices[i + 1] = LotVertex{Eigen::Vector2d(x, y), i + 1 == 13 || i + 1 == 16};
  }
  return lot;
}

}  // namespace valet::car
