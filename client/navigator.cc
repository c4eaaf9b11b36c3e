#include "client/navigator.h"

#include <algorithm>

namespace valet::car {
namespace {

// A robot coming to rest at its target stops once this close (fraction of
// the radius), or when it starts moving away again (it passed the closest
// point: a law without a speed profile overshoots).
constexpr double kParkedFraction = 0.25;

}  // namespace

Status Navigator::StandOn(VertexId vertex) {
  if (lot_->Find(vertex) == nullptr) {
    return Status::InvalidArgument("navigator: vertex " + std::to_string(vertex) +
                                   " is not in the lot");
  }
  path_.clear();
  next_ = 0;
  grant_id_ = 0;
  occupied_ = {vertex};
  last_vertex_ = vertex;
  return Status::Ok();
}

Status Navigator::Follow(std::int64_t grant_id, const std::vector<VertexId>& path,
                         const std::vector<VertexId>& claims) {
  // Arrived at the old grant's target and still coming to rest there: the
  // server counted that grant done on the arrival and may send the next one
  // at once. It starts where the old one ended, so it takes over.
  if (driving() && arrived_at_next_ && !path.empty() && path.front() == path_.back()) {
    next_ = path_.size();
    arrived_at_next_ = false;
  }
  if (driving()) {
    return Status::FailedPrecondition("navigator: grant " + std::to_string(grant_id_) +
                                      " is still being driven; stop it first");
  }
  for (VertexId v : path) {
    if (lot_->Find(v) == nullptr) {
      return Status::InvalidArgument("navigator: grant " + std::to_string(grant_id) +
                                     " names vertex " + std::to_string(v) +
                                     ", which is not in the lot");
    }
  }
  auto here = std::find(path.begin(), path.end(), last_vertex_);
  if (here == path.end() ||
      std::find(occupied_.begin(), occupied_.end(), last_vertex_) == occupied_.end()) {
    return Status::FailedPrecondition("navigator: grant " + std::to_string(grant_id) +
                                      " does not pass vertex " + std::to_string(last_vertex_) +
                                      ", where the car stands");
  }
  for (VertexId v : claims) {
    if (std::find(here + 1, path.end(), v) == path.end()) {
      return Status::InvalidArgument("navigator: grant " + std::to_string(grant_id) +
                                     " claims vertex " + std::to_string(v) +
                                     ", which is not on its path ahead of the car");
    }
  }
  grant_id_ = grant_id;
  path_ = path;
  claims_ = claims;
  resting_ = false;
  next_ = static_cast<std::size_t>(here - path.begin()) + 1;
  arrived_at_next_ = false;
  return Status::Ok();
}

Status Navigator::Clear(std::int64_t grant_id, VertexId vertex) {
  auto it = std::find(claims_.begin(), claims_.end(), vertex);
  if (!driving() || grant_id != grant_id_ || it == claims_.end()) {
    return Status::FailedPrecondition("navigator: vertex " + std::to_string(vertex) +
                                      " is not a claim of grant " + std::to_string(grant_id) +
                                      " being driven");
  }
  claims_.erase(it);
  resting_ = false;
  return Status::Ok();
}

Status Navigator::Cut(std::int64_t grant_id, const std::vector<VertexId>& path) {
  if (!driving() || grant_id != grant_id_ || path.empty() || path.size() > path_.size() ||
      !std::equal(path.begin(), path.end(), path_.begin()) || path.size() < next_) {
    return Status::FailedPrecondition("navigator: grant " + std::to_string(grant_id) +
                                      " cannot be cut to that path: it is not the grant being "
                                      "driven, or the car is already beyond its end");
  }
  path_.resize(path.size());
  std::erase_if(claims_, [&](VertexId v) {
    return std::find(path_.begin(), path_.end(), v) == path_.end();
  });
  if (next_ == path_.size()) {
    // Resting at (or coming to) the new end, which it arrived at already.
    stop_here_pending_ = true;
    resting_ = false;
  }
  return Status::Ok();
}

std::size_t Navigator::Limit() const {
  for (std::size_t i = 0; i < path_.size(); ++i) {
    if (std::find(claims_.begin(), claims_.end(), path_[i]) != claims_.end()) {
      return i == 0 ? 0 : i - 1;
    }
  }
  return path_.empty() ? 0 : path_.size() - 1;
}

std::optional<VertexId> Navigator::StopAtNextVertex() {
  if (!driving()) return std::nullopt;
  // Still inside the vertex it arrived at last: stop right there.
  if (!arrived_at_next_ && next_ > 0 && !occupied_.empty() &&
      occupied_.back() == path_[next_ - 1]) {
    path_.resize(next_);
    next_ = path_.size();
    stop_here_pending_ = true;
    claims_.clear();
    return path_.back();
  }
  path_.resize(next_ + 1);
  std::erase_if(claims_, [&](VertexId v) { return v != path_.back(); });
  return path_.back();
}

std::optional<VertexId> Navigator::next_vertex() const {
  if (!driving()) return std::nullopt;
  return path_[next_];
}

std::optional<VertexId> Navigator::target() const {
  if (!driving()) return std::nullopt;
  return path_.back();
}

std::optional<VertexId> Navigator::standing() const {
  if (driving() || occupied_.size() != 1) return std::nullopt;
  return occupied_.front();
}

double Navigator::DistanceTo(VertexId v, const Eigen::Vector2d& position) const {
  return (lot_->Find(v)->position - position).norm();
}

void Navigator::Finish(NavTick& tick) {
  tick.events.push_back({NavEvent::Kind::kGrantDone, path_.back()});
  next_ = path_.size();
  arrived_at_next_ = false;
}

NavTick Navigator::Tick(const Eigen::Vector2d& position) {
  NavTick tick;
  const double radius = lot_->policy.vertex_radius;
  // Release what the robot has left — but not its only hold when it has no
  // grant (a car always stands somewhere); while driving, the vertices
  // ahead are held too.
  for (auto it = occupied_.begin(); it != occupied_.end();) {
    const bool only_hold = occupied_.size() == 1 && !driving();
    if (!only_hold && DistanceTo(*it, position) > radius * (1 + kReleaseMarginFraction)) {
      tick.events.push_back({NavEvent::Kind::kDeparted, *it});
      it = occupied_.erase(it);
    } else {
      ++it;
    }
  }
  if (stop_here_pending_) {
    stop_here_pending_ = false;
    tick.events.push_back({NavEvent::Kind::kGrantDone, path_.back()});
  }
  if (!driving()) return tick;

  const std::size_t limit = Limit();
  if (next_ > limit) {
    // Waiting for a claim: come to rest within path_[limit], then stand.
    const VertexId hold = path_[limit];
    const double distance = DistanceTo(hold, position);
    if (!resting_ && (distance <= kParkedFraction * radius || distance > last_distance_)) {
      resting_ = true;
    }
    last_distance_ = distance;
    if (resting_ || paused_ || halted_) return tick;
    tick.steer = Steer{lot_->Find(hold)->position, true};
    return tick;
  }
  const VertexId next = path_[next_];
  const bool final_vertex = next_ + 1 == path_.size();
  const double distance = DistanceTo(next, position);
  if (!arrived_at_next_ && distance <= radius) {
    tick.events.push_back({NavEvent::Kind::kArrived, next});
    // A grant may pass again a vertex the robot has not left yet (rules.h R6): it is one hold.
    if (std::find(occupied_.begin(), occupied_.end(), next) == occupied_.end()) {
      occupied_.push_back(next);
    }
    last_vertex_ = next;
    if (final_vertex) {
      arrived_at_next_ = true;
    } else {
      ++next_;
    }
  } else if (arrived_at_next_ &&
             (distance <= kParkedFraction * radius || distance > last_distance_)) {
    last_distance_ = distance;
    Finish(tick);
    return tick;
  }
  last_distance_ = distance;
  if (paused_ || halted_) return tick;
  if (next_ > Limit()) {
    // Just arrived at the last cleared vertex: slow to rest within it.
    tick.steer = Steer{lot_->Find(path_[next_ - 1])->position, true};
    return tick;
  }
  const VertexId steer_to = path_[next_];
  tick.steer = Steer{lot_->Find(steer_to)->position, next_ == Limit()};
  return tick;
}

}  // namespace valet::car
