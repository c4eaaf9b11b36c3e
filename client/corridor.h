// Corridor: where a car may physically be, from what it was granted, and
// whether a pose is believable at all. Pure geometry over the car's lot map;
// no clock, no wheels, no gRPC.
//
// The rules it keeps (issue 20; VDA 5050 gives each node an allowed
// deviation for the same reason): the ledger's physical-occupancy invariant
// ("a car keeps a vertex until it has left it") only holds while the car is
// where the ledger thinks, so a car that finds itself elsewhere must stop
// and say so instead of driving on from a wrong belief.
// - Driving edge u → v: the centre stays within `max_deviation` of the
//   segment where it projects onto it, and beyond either end within the
//   vertex radius of that end (turning at a vertex, coming to rest).
// - Standing on u (no edge): within u's vertex radius.
// - Between two poses the robot cannot move farther than its wheels allow
//   in the simulated time between them (the wheel limit times the ticks,
//   with a margin for contact resolution). A longer move is a localisation
//   event — a teleport, a simulator restart, a new world — and is treated
//   as off the path even when it lands inside the corridor: the car does
//   not know what happened in between.
#ifndef VALET_CLIENT_CORRIDOR_H_
#define VALET_CLIENT_CORRIDOR_H_

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "client/lot_map.h"
#include "common/status.h"

namespace valet::car {

// The jump threshold is this many times the farthest the wheels can carry
// the robot, plus kJumpSlack units: a robot pushed by contact resolution
// moves a little more than its own wheels would, and the limit must never
// fire in normal driving. A teleport onto another lane moves ≥ 10 units.
inline constexpr double kJumpMargin = 2.0;
inline constexpr double kJumpSlack = 0.5;

// Distance from `p` to the segment a–b (to the nearest end where p projects
// beyond it). a == b: the distance to a.
double DistanceToSegment(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                         const Eigen::Vector2d& b);

// True when `p` is inside the corridor of edge a → b: within
// `max_deviation` of the segment where it projects onto it, or within
// `vertex_radius` of a or of b (which covers beyond the ends).
bool InEdgeCorridor(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                    double max_deviation, double vertex_radius);

// The farthest a pose may move over `ticks` poses messages of `tick_s`
// simulated seconds each, for wheels capped at `max_wheel_speed` units/s
// (a robot driving straight at the cap moves max_wheel_speed per second).
double JumpLimit(double max_wheel_speed, double tick_s, std::uint64_t ticks);

// The lot's numbers (vertex_radius, max_deviation, max_wheel_speed) come
// from the map on every check, so a welcome's new policy applies at once.
struct CorridorConfig {
  double tick_s = 0.1;            // simulated seconds per poses message (dss: 100 ms)
  // A vertex counts as stood on out to vertex_radius × (1 + this): the car
  // holds a vertex until it is that far out (navigator.h,
  // kReleaseMarginFraction), so the corridor must not end sooner.
  double hold_fraction = 0;
};

// Why a car stopped: where it is and what it was supposed to do.
struct OffPath {
  enum class Cause { kOutsideCorridor, kPoseJump };
  Cause cause = Cause::kOutsideCorridor;
  Eigen::Vector2d at = Eigen::Vector2d::Zero();
  VertexId from = 0;                // the vertex it drove from, or stood on
  std::optional<VertexId> to;       // the vertex it drove to; nullopt: standing
  double deviation = 0;             // kOutsideCorridor: distance from the edge (or vertex)
  double moved = 0;                 // kPoseJump: how far the pose moved
  double limit = 0;                 // the bound it broke
  std::vector<VertexId> nearest;    // up to 3 vertices, nearest first
  // For the operator (< 200 characters): "pose (70.0, 30.0) is 12.4 from
  // edge 6->10 (allowed 4.0); nearest 7 (10.0), 11 (14.1), 3 (14.1)".
  std::string Describe(const LotMap& lot) const;
};

// The up to `count` vertices nearest to `p`, nearest first (ties by id).
std::vector<VertexId> NearestVertices(const LotMap& lot, const Eigen::Vector2d& p,
                                      std::size_t count = 3);

class CorridorWatch {
 public:
  // INVALID_ARGUMENT naming the setting: tick not positive and finite,
  // hold_fraction negative or not finite.
  static Result<CorridorWatch> Create(CorridorConfig config);

  // One pose, the `sequence` of its poses message (consecutive messages are
  // one tick apart), and what the car believes: driving from → *to, or
  // standing on `from`. The first pose is compared with nothing for a jump.
  // Returns why the car is off its path, or nullopt when it is on it.
  // REQUIRES: lot.policy's radius, deviation and wheel limit are positive.
  std::optional<OffPath> Check(const LotMap& lot, const Eigen::Vector2d& p,
                               std::uint64_t sequence, VertexId from,
                               std::optional<VertexId> to);

  const CorridorConfig& config() const { return config_; }

 private:
  explicit CorridorWatch(CorridorConfig config) : config_(config) {}
  CorridorConfig config_;
  std::optional<Eigen::Vector2d> last_;
  std::uint64_t last_sequence_ = 0;
};

}  // namespace valet::car

#endif  // VALET_CLIENT_CORRIDOR_H_
