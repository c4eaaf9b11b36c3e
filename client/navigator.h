// Navigator: follows one granted path vertex by vertex. A pure state machine
// fed with the robot's position each tick; it says where to steer (or to
// stand still) and what to report. It knows nothing of gRPC or wheels.
//
// The rules it keeps (docs/design.md invariants 3 and 5):
// - It steers only toward the next vertex of its grant, so it never drives
//   onto a vertex it was not granted; of a pipelined grant, only up to the
//   vertex before its first claim, where it comes to rest (no overshoot)
//   until the claim is cleared — and it does not slow down for a claim
//   cleared before it gets there.
// - Arrival at a vertex is reported when the robot enters its radius; the
//   navigator then steers on toward the next vertex.
// - A vertex is reported left (released) only once the robot is outside its
//   radius (by a quarter of it, so a wobble cannot carry it back in), never
//   when it merely turns toward the next one.
// - Pause, resume, stop-at-next-vertex and halt take effect on the next Tick,
//   also in the middle of an edge.
#ifndef VALET_CLIENT_NAVIGATOR_H_
#define VALET_CLIENT_NAVIGATOR_H_

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "client/control_law.h"
#include "client/lot_map.h"
#include "common/status.h"

namespace valet::car {

// A vertex is released once the robot is this far (fraction of the radius)
// beyond its radius: a law that wobbles while turning (the paper's backs up
// when its target is behind) must not leave the radius, release, and cross
// back in — measured on the physics, the paper's law pokes 0.2 units out.
inline constexpr double kReleaseMarginFraction = 0.25;

struct NavEvent {
  enum class Kind {
    kArrived,    // entered the vertex's radius: it is occupied now
    kDeparted,   // left the vertex's radius: release it
    kGrantDone,  // came to rest at the end of the grant
  };
  Kind kind;
  VertexId vertex = 0;
  bool operator==(const NavEvent&) const = default;
};

struct NavTick {
  std::optional<Steer> steer;  // nullopt: stand still
  std::vector<NavEvent> events;
};

class Navigator {
 public:
  // REQUIRES: `lot` outlives the navigator.
  explicit Navigator(const LotMap* lot) : lot_(lot) {}

  // The robot stands on `vertex` (within its radius) with no grant.
  // INVALID_ARGUMENT for a vertex the lot does not have.
  Status StandOn(VertexId vertex);

  // Starts driving `path` (a grant's vertices) from the vertex the robot
  // stands on, which must be on the path; the robot drives to every later
  // vertex in order. FAILED_PRECONDITION while a grant is being driven or
  // when the path does not contain the standing vertex; INVALID_ARGUMENT for
  // a vertex the lot does not have. A path ending where it stands is done at once.
  // `claims` (pipelined grants, rules.h F2): vertices of the path the car
  // may not enter yet, in path order; it drives to the vertex before the
  // first of them and comes to rest there until Clear hands it over.
  Status Follow(std::int64_t grant_id, const std::vector<VertexId>& path,
                const std::vector<VertexId>& claims = {});
  // The server cleared `vertex` of grant `grant_id` (ServerCommand.cleared):
  // the car may drive on to it. FAILED_PRECONDITION for another grant or a
  // vertex that is not one of its claims.
  Status Clear(std::int64_t grant_id, VertexId vertex);
  // The server cut grant `grant_id` to `path` (ServerCommand.cut), a prefix
  // of it: the car stops at its last vertex (at once, when it is resting
  // there already). FAILED_PRECONDITION for another grant or a path that is
  // not a prefix reaching beyond where the car is.
  Status Cut(std::int64_t grant_id, const std::vector<VertexId>& path);

  void Pause() { paused_ = true; }
  void Resume() { paused_ = false; }
  // Cuts the grant at the next vertex: the vertex the robot is still inside
  // of, else the one it drives to. Returns it (the car reports stopping_at),
  // or nullopt when no grant is being driven.
  std::optional<VertexId> StopAtNextVertex();
  // Stand still for good (shutdown, hand-over).
  void Halt() { halted_ = true; }

  NavTick Tick(const Eigen::Vector2d& position);

  bool driving() const { return next_ < path_.size(); }
  // Resting at the last cleared vertex of its grant, waiting for a claim.
  bool waiting_for_clearance() const { return driving() && next_ > Limit(); }
  const std::vector<VertexId>& claims() const { return claims_; }
  bool paused() const { return paused_; }
  bool halted() const { return halted_; }
  std::int64_t grant_id() const { return grant_id_; }
  // The vertex it drives to; nullopt when not driving.
  std::optional<VertexId> next_vertex() const;
  // The last vertex it arrived at (or stood on); it may have left it since.
  VertexId last_vertex() const { return last_vertex_; }
  // Vertices it arrived at and has not yet left, oldest first.
  const std::vector<VertexId>& occupied() const { return occupied_; }
  // The path's target while driving.
  std::optional<VertexId> target() const;
  // Where it stands when it has no grant and is within a vertex: what it
  // says in a hello.
  std::optional<VertexId> standing() const;

 private:
  double DistanceTo(VertexId v, const Eigen::Vector2d& position) const;
  void Finish(NavTick& tick);
  // The index on path_ of the last vertex the car may enter: the one before
  // its first claim, else the target.
  std::size_t Limit() const;

  const LotMap* lot_;
  std::int64_t grant_id_ = 0;
  std::vector<VertexId> path_;
  std::vector<VertexId> claims_;       // of path_, in path order: not to be entered yet
  bool resting_ = false;               // came to rest at path_[Limit()], waiting for a claim
  std::size_t next_ = 0;               // index in path_ of the vertex driven to; == size: not driving
  bool arrived_at_next_ = false;       // final vertex: arrived, still coming to rest
  bool stop_here_pending_ = false;     // cut at a vertex it is inside of: done on the next Tick
  double last_distance_ = 0;           // to the final vertex on the previous tick
  std::vector<VertexId> occupied_;
  VertexId last_vertex_ = 0;
  bool paused_ = false;
  bool halted_ = false;
};

}  // namespace valet::car

#endif  // VALET_CLIENT_NAVIGATOR_H_
