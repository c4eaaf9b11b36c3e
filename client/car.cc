#include "client/car.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdio>

namespace valet::car {
namespace {

std::string FormatPath(const v1::Grant& grant) {
  std::string text;
  for (int v : grant.path()) text += (text.empty() ? "" : ",") + std::to_string(v);
  return text;
}

v1::ExceptionLevel ToProto(Level level) { return static_cast<v1::ExceptionLevel>(level); }

ObstructionConfig ObstructionConfigFor(const LotPolicy& policy) {
  ObstructionConfig c;
  c.ir_threshold = policy.ir_obstruction_threshold;
  c.critical_after =
      std::chrono::milliseconds(static_cast<std::int64_t>(policy.obstruction_timeout_s * 1000));
  return c;
}

}  // namespace

Result<std::unique_ptr<Car>> Car::Create(CarOptions options, LotMap lot, Session* session,
                                         const dss::RobotPose& first_pose, SteadyTime now,
                                         std::uint64_t sequence) {
  const double max_wheel = lot.policy.max_wheel_speed;
  VALET_ASSIGN_OR_RETURN(auto law,
                         MakeControlLaw(options.law, options.cruise_speed_per_s, max_wheel));
  VALET_ASSIGN_OR_RETURN(auto watch, ObstructionWatch::Create(ObstructionConfigFor(lot.policy)));
  VALET_ASSIGN_OR_RETURN(
      auto corridor, CorridorWatch::Create(
                         {.tick_s = options.sim_tick_s, .hold_fraction = kReleaseMarginFraction}));
  VALET_ASSIGN_OR_RETURN(auto battery,
                         Battery::Create({.level = options.battery,
                                          .charge_per_s = options.charge_per_s,
                                          .charged_threshold = lot.policy.battery_charged}));
  const Eigen::Vector2d at(first_pose.x, first_pose.y);
  const std::optional<VertexId> standing = lot.StandingOn(at);
  if (!standing) {
    return Status::FailedPrecondition(
        "robot " + std::to_string(first_pose.id) + " at (" + std::to_string(at.x()) + ", " +
        std::to_string(at.y()) + ") is within no vertex's radius (" +
        std::to_string(lot.policy.vertex_radius) + "); place it on a vertex of the lot");
  }
  std::unique_ptr<Car> car(new Car(std::move(options), std::move(lot), session, std::move(law),
                                   std::move(watch), std::move(corridor), std::move(battery)));
  VALET_RETURN_IF_ERROR(car->navigator_.StandOn(*standing));
  // The first pose is the start of the jump check.
  (void)car->corridor_.Check(car->lot_, at, sequence, *standing, std::nullopt);
  car->last_position_ = at;
  car->position_ = at;
  car->last_tick_ = now;
  spdlog::info("event=standing car={} vertex={} battery={:.2f} law={}", car->options_.car_id,
               *standing, car->battery_.level(), car->law_->name());
  session->SetHello(HelloInfo{*standing, car->battery_.level()});
  return car;
}

Car::Car(CarOptions options, LotMap lot, Session* session, std::unique_ptr<ControlLaw> law,
         ObstructionWatch watch, CorridorWatch corridor, Battery battery)
    : options_(std::move(options)),
      lot_(std::move(lot)),
      session_(session),
      law_(std::move(law)),
      navigator_(&lot_),
      watch_(watch),
      corridor_(corridor),
      battery_(battery) {}

WheelSpeeds Car::Tick(const dss::RobotPose& pose, SteadyTime now, std::uint64_t sequence) {
  const Eigen::Vector2d position(pose.x, pose.y);
  position_ = position;
  if (sim_lost_) {
    // Back, but the belief from before the loss is not trusted blindly: the
    // corridor check below compares this pose with the last one before the
    // loss (a restarted simulator respawns robots elsewhere) before the
    // navigator may act on it.
    sim_lost_ = false;
    spdlog::info("event=simulator_back car={}", options_.car_id);
    ReportException(true, v1::CRITICAL, v1::SIMULATOR_LINK_LOST, "poses arrive again");
  }
  ApplySessionEvents(now);
  StepBattery(position, now);

  // Before the navigator: a pose off the corridor must not count as an
  // arrival or a departure (the ledger would follow a position the car
  // cannot vouch for).
  const bool off_path = WatchCorridor(position, sequence);
  NavTick nav;
  if (!off_path) {
    nav = navigator_.Tick(position);
    HandleNavEvents(nav);
  }
  WatchHandOver(position);
  bool obstructed = false;
  WatchObstruction(pose, navigator_.driving() && !off_path, now, &obstructed);

  UpdateHello();
  // Every pose_report_every while it moves, and once more the tick it stops,
  // so an operator's map shows where it came to rest, not a pose from
  // before it got there.
  const bool moving = navigator_.driving() || off_path;
  if ((moving && now - last_pose_report_ >= options_.pose_report_every) ||
      (!moving && reported_moving_)) {
    last_pose_report_ = now;
    reported_moving_ = moving;
    v1::CarReport report;
    v1::Pose* p = report.mutable_pose();
    p->set_x(pose.x);
    p->set_y(pose.y);
    p->set_heading_rad(pose.angle_rad);
    p->set_next_vertex_id(off_path ? 0 : navigator_.next_vertex().value_or(0));
    session_->Send(std::move(report));
  }

  if (finished_) {
    LogState("finished");
  } else if (off_path) {
    LogState("off_path");
  } else if (!navigator_.driving()) {
    LogState("standing");
  } else if (navigator_.paused()) {
    LogState("paused");
  } else if (obstructed) {
    LogState("obstructed");
  } else if (battery_.empty()) {
    LogState("battery_empty");
  } else {
    LogState("driving");
  }
  if (off_path || !nav.steer || obstructed || battery_.empty() || finished_) return {};
  return law_->Step(position, pose.angle_rad, *nav.steer);
}

void Car::Idle(SteadyTime now, bool sim_stale) {
  ApplySessionEvents(now);
  if (sim_stale && !sim_lost_) {
    sim_lost_ = true;
    spdlog::error("event=simulator_lost car={} why=\"no pose of the own robot\"", options_.car_id);
    ReportException(false, v1::CRITICAL, v1::SIMULATOR_LINK_LOST,
                    "no pose of the own robot from the simulator; wheels cannot be commanded");
  }
}

void Car::ApplySessionEvents(SteadyTime now) {
  for (const SessionEvent& e : session_->TakeEvents()) {
    switch (e.kind) {
      case SessionEvent::Kind::kCommand:
        OnCommand(e.command, now);
        break;
      case SessionEvent::Kind::kDisconnected:
        welcomed_ = false;
        if (off_path_) break;  // stopped already; nothing to finish
        // Finish the edge it is on and stop at its end: the server may not
        // see our reports, and it resyncs us from where we stand.
        if (const auto stop = navigator_.StopAtNextVertex()) {
          spdlog::warn("event=stopping_at car={} vertex={} why=\"server lost\"", options_.car_id,
                       *stop);
        }
        break;
      case SessionEvent::Kind::kGranted:
        Drive(e.grant, "ReservePath after resync");
        break;
      case SessionEvent::Kind::kReserveFailed:
        spdlog::warn("event=reserve_failed car={} why=\"{}\"", options_.car_id, e.detail);
        mission_target_.reset();
        break;
    }
  }
}

void Car::OnCommand(const v1::ServerCommand& command, SteadyTime now) {
  switch (command.command_case()) {
    case v1::ServerCommand::kWelcome:
      OnWelcome(command.welcome(), now);
      return;
    case v1::ServerCommand::kNavigate:
      Drive(command.navigate().grant(), command.navigate().reason());
      return;
    case v1::ServerCommand::kPause:
      navigator_.Pause();
      spdlog::info("event=pause car={} reason=\"{}\"", options_.car_id, command.pause().reason());
      return;
    case v1::ServerCommand::kResume:
      navigator_.Resume();
      spdlog::info("event=resume car={} reason=\"{}\"", options_.car_id, command.resume().reason());
      return;
    case v1::ServerCommand::kStopAtNextVertex:
      if (off_path_) return;  // stopped already, and its grant is the server's to settle
      if (const auto stop = navigator_.StopAtNextVertex()) {
        mission_target_ = *stop;
        spdlog::info("event=stopping_at car={} vertex={} reason=\"{}\"", options_.car_id, *stop,
                     command.stop_at_next_vertex().reason());
        v1::CarReport report;
        report.mutable_stopping_at()->set_vertex_id(*stop);
        session_->Send(std::move(report));
      }
      return;
    case v1::ServerCommand::kShutdown:
      navigator_.Halt();
      finished_ = true;
      spdlog::warn("event=shutdown car={} reason=\"{}\"", options_.car_id,
                   command.shutdown().reason());
      return;
    case v1::ServerCommand::kHandOver:
      navigator_.Halt();
      handed_over_at_ = navigator_.last_vertex();
      spdlog::info("event=hand_over car={} vertex={} reason=\"{}\"", options_.car_id,
                   navigator_.last_vertex(), command.hand_over().reason());
      return;
    case v1::ServerCommand::kCharge: {
      const auto target = navigator_.target();
      const LotVertex* coming_to = target ? lot_.Find(*target) : nullptr;
      if (coming_to != nullptr && coming_to->charging &&
          navigator_.next_vertex() == navigator_.target()) {
        charge_pending_ = true;  // arrived at the charger, still coming to rest
        spdlog::info("event=charge_pending car={} vertex={}", options_.car_id, *target);
        return;
      }
      StartCharging();
      return;
    }
    case v1::ServerCommand::kResync:
      OnResync(command.resync());
      return;
    case v1::ServerCommand::kCleared: {
      const v1::Cleared& c = command.cleared();
      if (Status s = navigator_.Clear(c.grant_id(), c.vertex_id()); !s.ok()) {
        spdlog::warn("event=cleared_ignored car={} grant={} vertex={} why=\"{}\"",
                     options_.car_id, c.grant_id(), c.vertex_id(), s.message());
        return;
      }
      spdlog::info("event=cleared car={} grant={} vertex={} from={}", options_.car_id,
                   c.grant_id(), c.vertex_id(), c.from());
      return;
    }
    case v1::ServerCommand::kCut: {
      const v1::GrantCut& c = command.cut();
      const std::vector<VertexId> path(c.grant().path().begin(), c.grant().path().end());
      if (Status s = navigator_.Cut(c.grant().grant_id(), path); !s.ok()) {
        spdlog::error("event=cut_refused car={} grant={} why=\"{}\"", options_.car_id,
                      c.grant().grant_id(), s.message());
        ReportException(false, v1::WARNING, v1::OTHER, s.message().substr(0, 200));
        return;
      }
      // The rest of the way waits again in its old place (a Navigate comes);
      // without a requeue the mission ends here.
      if (c.requeued_request_id() == 0) mission_target_.reset();
      spdlog::warn("event=cut car={} grant={} stop_at={} before={} requeued={} reason=\"{}\"",
                   options_.car_id, c.grant().grant_id(), path.empty() ? 0 : path.back(),
                   c.before(), c.requeued_request_id(), c.reason());
      return;
    }
    case v1::ServerCommand::kRejected:
      spdlog::warn("event=report_rejected car={} report={} code={} why=\"{}\"", options_.car_id,
                   command.rejected().report(), command.rejected().code(),
                   command.rejected().message());
      return;
    case v1::ServerCommand::COMMAND_NOT_SET:
      return;
  }
}

void Car::OnWelcome(const v1::Welcome& w, SteadyTime now) {
  welcomed_ = true;
  // The welcome's policy is the server's word; it replaces what GetMap said.
  lot_.policy = PolicyFromProto(w.policy());
  battery_.set_charged_threshold(lot_.policy.battery_charged);
  // Say again what still holds: the server forgot it with the old stream.
  ReportBattery();
  if (!sim_lost_) {
    // Where the robot is: the server checks an operator's resync against
    // the session's last pose (Admin.ResyncCar), and a standing car sends
    // no pose reports otherwise.
    v1::CarReport report;
    report.mutable_pose()->set_x(position_.x());
    report.mutable_pose()->set_y(position_.y());
    session_->Send(std::move(report));
  }
  if (const auto current = watch_.Current(now)) {
    ReportException(false, ToProto(current->level), v1::OBSTRUCTION, current->Describe());
  }
  if (sim_lost_) {
    ReportException(false, v1::CRITICAL, v1::SIMULATOR_LINK_LOST, "no pose from the simulator");
  }
  if (off_path_) {
    // Still off the path: a resumed grant is not driven, only a resync ends it.
    ReportOffPath(off_path_->Describe(lot_));
    return;
  }
  if (w.resumed() && w.has_grant() && w.grant().path_size() > 0) {
    Drive(w.grant(), "resumed after reconnect");
    return;
  }
  // The server kept no grant for us, but we were sent somewhere: ask again.
  const auto standing = navigator_.standing();
  if (mission_target_ && standing && *mission_target_ != *standing && !navigator_.driving()) {
    spdlog::info("event=reserve car={} target={} why=\"mission cut by a lost server\"",
                 options_.car_id, *mission_target_);
    session_->ReserveTarget(*mission_target_);
  }
}

void Car::Drive(const v1::Grant& grant, const std::string& why) {
  if (finished_) return;
  if (off_path_) {
    spdlog::error("event=grant_refused car={} grant={} why=\"off the path; resync first\"",
                  options_.car_id, grant.grant_id());
    ReportOffPath("grant " + std::to_string(grant.grant_id()) +
                  " refused: off the path, resync first; " + off_path_->Describe(lot_));
    return;
  }
  const std::vector<VertexId> path(grant.path().begin(), grant.path().end());
  std::vector<VertexId> claims;
  for (const v1::Claim& c : grant.claims()) claims.push_back(c.vertex_id());
  if (Status s = navigator_.Follow(grant.grant_id(), path, claims); !s.ok()) {
    spdlog::error("event=grant_refused car={} grant={} why=\"{}\"", options_.car_id,
                  grant.grant_id(), s.message());
    ReportException(false, v1::WARNING, v1::OTHER, s.message().substr(0, 200));
    return;
  }
  battery_.StopCharging();
  charge_pending_ = false;
  mission_target_ = path.back();
  spdlog::info("event=drive car={} grant={} path={} claims={} from={} why=\"{}\"", options_.car_id,
               grant.grant_id(), FormatPath(grant), claims.size(), navigator_.last_vertex(), why);
}

void Car::HandleNavEvents(const NavTick& nav) {
  for (const NavEvent& e : nav.events) {
    switch (e.kind) {
      case NavEvent::Kind::kArrived:
        spdlog::info("event=arrived car={} vertex={}", options_.car_id, e.vertex);
        session_->ReportArrival(e.vertex);
        break;
      case NavEvent::Kind::kDeparted:
        spdlog::info("event=departed car={} vertex={}", options_.car_id, e.vertex);
        session_->ReleaseVertex(e.vertex);
        break;
      case NavEvent::Kind::kGrantDone:
        spdlog::info("event=grant_done car={} grant={} vertex={}", options_.car_id,
                     navigator_.grant_id(), e.vertex);
        if (mission_target_ == e.vertex) mission_target_.reset();
        if (charge_pending_) StartCharging();
        break;
    }
  }
}

void Car::WatchObstruction(const dss::RobotPose& pose, bool driving, SteadyTime now,
                           bool* obstructed) {
  std::optional<ObstructionReport> report;
  if (driving) {
    const ObstructionTick tick = watch_.Step(pose.ir, now);
    *obstructed = tick.obstructed;
    report = tick.report;
  } else {
    report = watch_.Reset(now);
  }
  if (!report) return;
  const std::string detail = report->Describe();
  if (report->cleared) {
    spdlog::info("event=obstruction_cleared car={} after_ms={} level={}", options_.car_id,
                 report->duration.count(), LevelName(report->level));
  } else {
    spdlog::warn("event=obstruction car={} level={} ir={:.2f}", options_.car_id,
                 LevelName(report->level), report->min_reading);
  }
  ReportException(report->cleared, ToProto(report->level), v1::OBSTRUCTION, detail);
}

void Car::StartCharging() {
  charge_pending_ = false;
  if (off_path_) {
    ReportException(false, v1::WARNING, v1::OTHER, "told to charge but off the path");
    return;
  }
  const auto standing = navigator_.standing();
  const LotVertex* here = standing ? lot_.Find(*standing) : nullptr;
  if (here == nullptr || !here->charging) {
    spdlog::warn("event=charge_refused car={} why=\"not standing on a charging vertex\"",
                 options_.car_id);
    ReportException(false, v1::WARNING, v1::OTHER,
                    "told to charge but not standing on a charging vertex");
    return;
  }
  battery_.StartCharging();
  spdlog::info("event=charging car={} vertex={} battery={:.2f}", options_.car_id, *standing,
               battery_.level());
}

bool Car::WatchCorridor(const Eigen::Vector2d& position, std::uint64_t sequence) {
  // Handed over or finished, the car no longer drives: the user moves it.
  // Still checked for the jump bound, so a later resync starts afresh.
  const bool watching = !handed_over_at_ && !finished_ && !off_path_;
  std::optional<OffPath> off = corridor_.Check(lot_, position, sequence, navigator_.last_vertex(),
                                               navigator_.next_vertex());
  if (!watching) return off_path_.has_value();
  if (!off) return false;
  GoOffPath(std::move(*off), "");
  return true;
}

void Car::GoOffPath(OffPath off, const std::string& why) {
  off_path_ = std::move(off);
  const std::string detail = why + off_path_->Describe(lot_);
  spdlog::error("event=off_path car={} cause={} x={:.2f} y={:.2f} from={} to={} why=\"{}\"",
                options_.car_id,
                off_path_->cause == OffPath::Cause::kPoseJump ? "pose_jump" : "corridor",
                off_path_->at.x(), off_path_->at.y(), off_path_->from, off_path_->to.value_or(0),
                detail);
  ReportOffPath(detail);
}

void Car::ReportOffPath(const std::string& detail) {
  v1::CarReport report;
  v1::ExceptionReport* e = report.mutable_exception();
  e->set_cleared(false);
  e->set_level(v1::CRITICAL);
  e->set_kind(v1::OFF_PATH);
  // Where the robot is, not where the car believed it was.
  e->set_vertex_id(lot_.StandingOn(position_).value_or(0));
  e->set_detail(detail.substr(0, 200));
  v1::Pose* p = e->mutable_pose();
  p->set_x(position_.x());
  p->set_y(position_.y());
  for (VertexId v : NearestVertices(lot_, position_)) e->add_nearest_vertex_ids(v);
  session_->Send(std::move(report));
}

void Car::OnResync(const v1::Resync& resync) {
  const VertexId v = resync.vertex_id();
  const LotVertex* vertex = lot_.Find(v);
  std::string refusal;
  if (vertex == nullptr) {
    refusal = "vertex " + std::to_string(v) + " is not in the lot";
  } else if (sim_lost_) {
    refusal = "no pose from the simulator";
  } else if (const double d = (vertex->position - position_).norm(); d > lot_.policy.vertex_radius) {
    char text[96];
    std::snprintf(text, sizeof text, "the robot is %.1f from vertex %d (radius %.1f)", d, v,
                  lot_.policy.vertex_radius);
    refusal = text;
  }
  if (!refusal.empty()) {
    // The server has us where we are not: that is being off the path too.
    spdlog::error("event=resync_refused car={} vertex={} why=\"{}\"", options_.car_id, v, refusal);
    const std::string why = "resync to " + std::to_string(v) + " refused: " + refusal + "; ";
    if (off_path_) {
      ReportOffPath(why + off_path_->Describe(lot_));
      return;
    }
    OffPath off;
    off.at = position_;
    off.from = navigator_.last_vertex();
    off.to = navigator_.next_vertex();
    off.nearest = NearestVertices(lot_, position_);
    GoOffPath(std::move(off), why);
    return;
  }
  // The server's word on where we stand, and we do stand there: no grant,
  // no mission, the navigator starts afresh from this vertex.
  (void)navigator_.StandOn(v);
  mission_target_.reset();
  charge_pending_ = false;
  spdlog::info("event=resynced car={} vertex={} reason=\"{}\"", options_.car_id, v,
               resync.reason());
  if (off_path_) {
    off_path_.reset();
    ReportException(true, v1::CRITICAL, v1::OFF_PATH,
                    "resynced on vertex " + std::to_string(v) + ": " + resync.reason());
  }
  UpdateHello();
}

void Car::UpdateHello() {
  if (off_path_) {
    // A reconnect says where the robot is, not what the car believed: as a
    // freshly started car would (the server resyncs it from there).
    const std::optional<VertexId> on = lot_.StandingOn(position_);
    session_->SetHello(on ? std::optional<HelloInfo>(HelloInfo{*on, battery_.level()})
                          : std::nullopt);
    return;
  }
  if (const auto standing = navigator_.standing()) {
    session_->SetHello(HelloInfo{*standing, battery_.level()});
  } else {
    session_->SetHello(std::nullopt);
  }
}

void Car::WatchHandOver(const Eigen::Vector2d& position) {
  if (!handed_over_at_ || finished_) return;
  const LotVertex* pickup = lot_.Find(*handed_over_at_);
  const double margin = lot_.policy.vertex_radius * (1 + kReleaseMarginFraction);
  if (pickup != nullptr && (pickup->position - position).norm() <= margin) return;
  // The user drove it away: the pick-up vertex is free, and the car has
  // left the lot (the server ends its holds on this departure).
  spdlog::info("event=driven_away car={} vertex={}", options_.car_id, *handed_over_at_);
  session_->ReleaseVertex(*handed_over_at_);
  finished_ = true;
}

void Car::StepBattery(const Eigen::Vector2d& position, SteadyTime now) {
  const double distance = last_position_ ? (position - *last_position_).norm() : 0;
  const double elapsed_s =
      last_tick_ ? std::chrono::duration<double>(now - *last_tick_).count() : 0;
  last_position_ = position;
  last_tick_ = now;
  const BatteryTick tick = battery_.Step(distance, elapsed_s);
  if (tick.charged) {
    spdlog::info("event=charged car={} battery={:.2f}", options_.car_id, battery_.level());
  }
  if (tick.report) ReportBattery();
  if (tick.emptied && !battery_empty_reported_) {
    battery_empty_reported_ = true;
    spdlog::error("event=battery_empty car={}", options_.car_id);
    ReportException(false, v1::CRITICAL, v1::BATTERY_EMPTY, "battery empty: the car cannot drive");
  }
}

void Car::ReportException(bool cleared, v1::ExceptionLevel level, v1::ExceptionKind kind,
                          const std::string& detail) {
  v1::CarReport report;
  v1::ExceptionReport* e = report.mutable_exception();
  e->set_cleared(cleared);
  e->set_level(level);
  e->set_kind(kind);
  e->set_vertex_id(WhereAbouts());
  e->set_detail(detail.substr(0, 200));
  session_->Send(std::move(report));
}

void Car::ReportBattery() {
  v1::CarReport report;
  report.mutable_battery()->set_battery(battery_.level());
  session_->Send(std::move(report));
}

VertexId Car::WhereAbouts() const {
  return navigator_.next_vertex().value_or(navigator_.last_vertex());
}

void Car::LogState(const char* state) {
  if (logged_state_ == state) return;
  logged_state_ = state;
  spdlog::info("event=state car={} state={} vertex={} next={} grant={}", options_.car_id, state,
               navigator_.last_vertex(), navigator_.next_vertex().value_or(0),
               navigator_.grant_id());
}

}  // namespace valet::car
