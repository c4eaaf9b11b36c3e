#include "client/car.h"

#include <spdlog/spdlog.h>

#include <algorithm>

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
                                         const dss::RobotPose& first_pose, SteadyTime now) {
  const double max_wheel = lot.policy.max_wheel_speed;
  auto law = MakeControlLaw(options.law, options.cruise_speed_per_s, max_wheel);
  if (!law.ok()) return law.status();
  auto watch = ObstructionWatch::Create(ObstructionConfigFor(lot.policy));
  if (!watch.ok()) return watch.status();
  auto battery = Battery::Create({.level = options.battery,
                                  .charge_per_s = options.charge_per_s,
                                  .charged_threshold = lot.policy.battery_charged});
  if (!battery.ok()) return battery.status();
  const Eigen::Vector2d at(first_pose.x, first_pose.y);
  const std::optional<VertexId> standing = lot.StandingOn(at);
  if (!standing) {
    return Status::FailedPrecondition(
        "robot " + std::to_string(first_pose.id) + " at (" + std::to_string(at.x()) + ", " +
        std::to_string(at.y()) + ") is within no vertex's radius (" +
        std::to_string(lot.policy.vertex_radius) + "); place it on a vertex of the lot");
  }
  std::unique_ptr<Car> car(new Car(std::move(options), std::move(lot), session,
                                   std::move(law).value(), std::move(watch).value(),
                                   std::move(battery).value()));
  VALET_RETURN_IF_ERROR(car->navigator_.StandOn(*standing));
  car->last_position_ = at;
  car->last_tick_ = now;
  spdlog::info("event=standing car={} vertex={} battery={:.2f} law={}", car->options_.car_id,
               *standing, car->battery_.level(), car->law_->name());
  session->SetHello(HelloInfo{*standing, car->battery_.level()});
  return car;
}

Car::Car(CarOptions options, LotMap lot, Session* session, std::unique_ptr<ControlLaw> law,
         ObstructionWatch watch, Battery battery)
    : options_(std::move(options)),
      lot_(std::move(lot)),
      session_(session),
      law_(std::move(law)),
      navigator_(&lot_),
      watch_(watch),
      battery_(battery) {}

WheelSpeeds Car::Tick(const dss::RobotPose& pose, SteadyTime now) {
  const Eigen::Vector2d position(pose.x, pose.y);
  if (sim_lost_) {
    sim_lost_ = false;
    spdlog::info("event=simulator_back car={}", options_.car_id);
    ReportException(true, v1::CRITICAL, v1::SIMULATOR_LINK_LOST, "poses arrive again");
  }
  ApplySessionEvents(now);
  StepBattery(position, now);

  const NavTick nav = navigator_.Tick(position);
  HandleNavEvents(nav);
  WatchHandOver(position);
  bool obstructed = false;
  WatchObstruction(pose, navigator_.driving(), now, &obstructed);

  if (const auto standing = navigator_.standing()) {
    session_->SetHello(HelloInfo{*standing, battery_.level()});
  } else {
    session_->SetHello(std::nullopt);
  }
  if (navigator_.driving() && now - last_pose_report_ >= options_.pose_report_every) {
    last_pose_report_ = now;
    v1::CarReport report;
    v1::Pose* p = report.mutable_pose();
    p->set_x(pose.x);
    p->set_y(pose.y);
    p->set_heading_rad(pose.angle_rad);
    p->set_next_vertex_id(navigator_.next_vertex().value_or(0));
    session_->Send(std::move(report));
  }

  if (finished_) {
    LogState("finished");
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
  if (!nav.steer || obstructed || battery_.empty() || finished_) return {};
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
  if (const auto current = watch_.Current(now)) {
    ReportException(false, ToProto(current->level), v1::OBSTRUCTION, current->Describe());
  }
  if (sim_lost_) {
    ReportException(false, v1::CRITICAL, v1::SIMULATOR_LINK_LOST, "no pose from the simulator");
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
  const std::vector<VertexId> path(grant.path().begin(), grant.path().end());
  if (Status s = navigator_.Follow(grant.grant_id(), path); !s.ok()) {
    spdlog::error("event=grant_refused car={} grant={} why=\"{}\"", options_.car_id,
                  grant.grant_id(), s.message());
    ReportException(false, v1::WARNING, v1::OTHER, s.message().substr(0, 200));
    return;
  }
  battery_.StopCharging();
  charge_pending_ = false;
  mission_target_ = path.back();
  spdlog::info("event=drive car={} grant={} path={} from={} why=\"{}\"", options_.car_id,
               grant.grant_id(), FormatPath(grant), navigator_.last_vertex(), why);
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
