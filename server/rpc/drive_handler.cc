// Fleet.Drive on gRPC's callback API: the car's session stream. Attach on
// hello, apply each report through the ledger, then hand it to the parking
// manager; quarantine the car when the stream ends unexpectedly. No thread
// is the car's: each report is handled on the CallWorkers, and the next is
// read only once it has been.
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>

#include "common/caller_text.h"
#include "server/lot/corridor.h"
#include "server/rpc/access_policy.h"
#include "server/rpc/car_resync.h"
#include "server/rpc/convert.h"
#include "server/rpc/fleet_handlers.h"

namespace valet::rpc {
namespace {

std::string_view ReportName(v1::CarReport::ReportCase c) {
  switch (c) {
    case v1::CarReport::kHello: return "hello";
    case v1::CarReport::kPose: return "pose";
    case v1::CarReport::kArrived: return "arrived";
    case v1::CarReport::kDeparted: return "departed";
    case v1::CarReport::kException: return "exception";
    case v1::CarReport::kBattery: return "battery";
    case v1::CarReport::kHeartbeat: return "heartbeat";
    case v1::CarReport::kStoppingAt: return "stopping_at";
    case v1::CarReport::REPORT_NOT_SET: break;
  }
  return "empty";
}

Status CheckBattery(double battery) {
  if (!std::isfinite(battery) || battery < 0 || battery > 1) {
    return Status::InvalidArgument("battery must be a fraction in 0..1, got " +
                                   std::to_string(battery));
  }
  return Status::Ok();
}

// hello.car_id first, before any other field and any lookup: a bad id is
// refused as the field it is, saying what a valid id looks like (a huge one
// named by its head and length, never echoed whole).
Status CheckHello(const v1::Hello& hello) {
  VALET_RETURN_IF_ERROR(CheckCarId("hello.car_id", hello.car_id()));
  if (hello.robot_id() < 0) {
    return Status::InvalidArgument("hello.robot_id must be >= 0 (dss ids start at 0), got " +
                                   std::to_string(hello.robot_id()));
  }
  return CheckBattery(hello.battery());
}

Status CheckFinite(std::string_view field, double value) {
  if (std::isfinite(value)) return Status::Ok();
  return Status::InvalidArgument(std::string(field) + " must be a finite number, got " +
                                 std::to_string(value));
}

Status CheckPose(RpcCore& core, const v1::Pose& pose) {
  VALET_RETURN_IF_ERROR(CheckFinite("pose.x", pose.x()));
  VALET_RETURN_IF_ERROR(CheckFinite("pose.y", pose.y()));
  VALET_RETURN_IF_ERROR(CheckFinite("pose.heading_rad", pose.heading_rad()));
  if (pose.next_vertex_id() != 0 && !core.lot().Contains(pose.next_vertex_id())) {
    return Status::InvalidArgument("pose.next_vertex_id " + std::to_string(pose.next_vertex_id()) +
                                   " is not in the lot (0 when standing still)");
  }
  return Status::Ok();
}

Status FollowOffPathCar(RpcCore& core, const CarSession& s, const v1::ExceptionReport& e);

Status ApplyException(RpcCore& core, const CarSession& s, const v1::ExceptionReport& e) {
  if (e.level() == v1::EXCEPTION_LEVEL_UNSPECIFIED || !v1::ExceptionLevel_IsValid(e.level())) {
    return Status::InvalidArgument("exception.level must be WARNING, URGENT, CRITICAL or FATAL");
  }
  if (e.kind() == v1::EXCEPTION_KIND_UNSPECIFIED || !v1::ExceptionKind_IsValid(e.kind())) {
    return Status::InvalidArgument("exception.kind must be set (OBSTRUCTION, LOCALISATION_LOST, ...)");
  }
  VALET_RETURN_IF_ERROR(core.CheckText("exception.detail", e.detail(), false));
  std::optional<VertexId> vertex;
  if (e.vertex_id() != 0) {
    if (!core.lot().Contains(e.vertex_id())) {
      return Status::InvalidArgument("exception.vertex_id " + std::to_string(e.vertex_id()) +
                                     " is not in the lot");
    }
    vertex = e.vertex_id();
  }
  if (e.has_pose()) {
    VALET_RETURN_IF_ERROR(CheckFinite("exception.pose.x", e.pose().x()));
    VALET_RETURN_IF_ERROR(CheckFinite("exception.pose.y", e.pose().y()));
    VALET_RETURN_IF_ERROR(CheckFinite("exception.pose.heading_rad", e.pose().heading_rad()));
  }
  if (e.nearest_vertex_ids_size() > 3) {
    return Status::InvalidArgument("exception.nearest_vertex_ids holds at most 3 vertices, got " +
                                   std::to_string(e.nearest_vertex_ids_size()));
  }
  for (int v : e.nearest_vertex_ids()) {
    if (!core.lot().Contains(v)) {
      return Status::InvalidArgument("exception.nearest_vertex_ids: " + std::to_string(v) +
                                     " is not in the lot");
    }
  }
  std::string where;
  if (e.has_pose()) {
    char text[64];
    std::snprintf(text, sizeof text, " x=%.2f y=%.2f", e.pose().x(), e.pose().y());
    where = text;
  }
  if (e.nearest_vertex_ids_size() > 0) {
    where += " nearest=";
    for (int i = 0; i < e.nearest_vertex_ids_size(); ++i) {
      where += (i ? "," : "") + std::to_string(e.nearest_vertex_ids(i));
    }
  }
  const std::string detail = std::string("state=") + (e.cleared() ? "cleared" : "start") +
                             " level=" + v1::ExceptionLevel_Name(e.level()) +
                             " kind=" + v1::ExceptionKind_Name(e.kind()) + where +
                             (e.detail().empty() ? "" : " detail=" + e.detail());
  VALET_RETURN_IF_ERROR(core.ledger().Record(AuditKind::kException, s.car_id, vertex, detail));
  const bool serious = e.level() == v1::CRITICAL || e.level() == v1::FATAL;
  core.sessions().Touch(s.session_id, [&](CarSession& cs) {
    if (e.has_pose()) cs.pose = Point{e.pose().x(), e.pose().y()};
    if (e.kind() == v1::OFF_PATH && e.cleared()) cs.resync_told.reset();
    if (e.kind() == v1::OBSTRUCTION) cs.obstructed = !e.cleared();
    if (serious) cs.faulted = !e.cleared();
  });
  core.PublishCarEvent(s.car_id, "exception", detail);
  if (e.kind() == v1::OFF_PATH && !e.cleared() && e.has_pose()) {
    VALET_RETURN_IF_ERROR(FollowOffPathCar(core, s, e));
  }
  if (e.kind() == v1::OBSTRUCTION) {
    core.ToManager([car = s.car_id, at = e.vertex_id(), cleared = e.cleared()](ParkingManager& m) {
      m.OnObstruction(car, at, cleared);
    });
  }
  return Status::Ok();
}

// Rule C5: an off-path car whose robot stands within a vertex's radius is
// resynced there when that is safe; the ledger says when it is not (a doubt
// only an operator settles), which is logged, not an error of the report.
void AutoResync(RpcCore& core, const CarSession& s, Point pose) {
  const Vertex* on = nullptr;
  double best = core.lot().policy().vertex_radius;
  for (const Vertex& v : core.lot().vertices()) {
    const double d = std::hypot(pose.x - v.position.x, pose.y - v.position.y);
    if (d <= best) {
      best = d;
      on = &v;
    }
  }
  if (on == nullptr) return;  // between vertices: only the operator, once it stands on one
  const std::optional<CarSession> now = core.sessions().FindCar(s.car_id);
  if (now && now->resync_told) {
    // Told a resync and answered OFF_PATH: the car refused it (its robot is
    // not there, or it has no pose). Not again on its own; the operator
    // decides.
    spdlog::warn("event=no_auto_resync car={} vertex={} why=\"the car refused the resync to {}; "
                 "an operator resyncs it (Admin.ResyncCar)\"",
                 s.car_id, on->id, *now->resync_told);
    return;
  }
  auto done = ResyncCar(core, s.car_id, on->id, "off_path pose within the vertex's radius", true);
  if (!done.ok()) {
    spdlog::info("event=no_auto_resync car={} vertex={} why=\"{}\"", s.car_id, on->id,
                 done.status().message());
  }
}

// OFF_PATH: the ledger follows the robot, not the plan (rules.h, C1-C3).
// A vertex another car holds where this robot stands: both are paused, and
// the operator reads an "off_path_conflict" row and car event.
Status FollowOffPathCar(RpcCore& core, const CarSession& s, const v1::ExceptionReport& e) {
  const std::vector<VertexId> at = VerticesAt(core.lot(), Point{e.pose().x(), e.pose().y()});
  VALET_ASSIGN_OR_RETURN(auto outcome, core.ledger().FollowPose(s.car_id, s.epoch, at, "off_path"));
  const auto ids = [](const std::vector<VertexId>& vs) {
    std::string text;
    for (VertexId v : vs) text += (text.empty() ? "" : ",") + std::to_string(v);
    return text.empty() ? std::string("-") : text;
  };
  spdlog::warn("event=off_path car={} at={} taken={} released={} contested={}", s.car_id, ids(at),
               ids(outcome.taken), ids(outcome.released), outcome.contested.size());
  for (const Conflict& c : outcome.contested) {
    const std::string detail = "vertex=" + std::to_string(c.vertex) + " holder=" + c.holder +
                               " why=\"" + s.car_id + "'s robot stands on a vertex " + c.holder +
                               " holds; both stopped\"";
    VALET_RETURN_IF_ERROR(
        core.ledger().Record(AuditKind::kOffPathConflict, s.car_id, c.vertex, detail));
    core.PublishCarEvent(s.car_id, "off_path_conflict", detail);
    v1::ServerCommand pause;
    pause.mutable_pause()->set_reason("off-path car " + s.car_id + " stands on vertex " +
                                      std::to_string(c.vertex));
    for (const std::string& car : {s.car_id, c.holder}) {
      if (car == kOperatorHolder) continue;
      core.sessions().Update(car, [](CarSession& cs) { cs.paused = true; });
      core.sessions().Push(car, pause);
    }
  }
  if (outcome.contested.empty()) AutoResync(core, s, Point{e.pose().x(), e.pose().y()});
  return Status::Ok();
}

Status ApplyReport(RpcCore& core, const CarSession& s, const v1::CarReport& r) {
  Ledger& ledger = core.ledger();
  switch (r.report_case()) {
    case v1::CarReport::kHello:
      return Status::InvalidArgument("hello is only the first message of a stream; open a new "
                                     "Drive to resync");
    case v1::CarReport::kPose:
      // Checked, then kept as the session's last pose, for a resync (rules.h,
      // C4) and operators' maps (ListCars): the car's vertex comes from
      // arrivals. A car sending NaN or a vertex the lot lacks is broken and
      // should hear so.
      VALET_RETURN_IF_ERROR(CheckPose(core, r.pose()));
      core.sessions().Touch(s.session_id, [&](CarSession& cs) {
        cs.pose = Point{r.pose().x(), r.pose().y()};
        cs.map_pose = r.pose();
        cs.map_pose_ms = cs.last_report_ms;
      });
      return Status::Ok();
    case v1::CarReport::kHeartbeat:
      return Status::Ok();  // being alive is the news
    case v1::CarReport::kArrived:
    case v1::CarReport::kDeparted:
      // Answered once their commit lands, without a thread waiting for it.
      return Status::Internal("arrivals and departures are applied by DriveCall::Apply");
    case v1::CarReport::kStoppingAt: {
      const VertexId v = r.stopping_at().vertex_id();
      VALET_RETURN_IF_ERROR(
          ledger.StopAt(s.car_id, s.epoch, v, "car stops at its next vertex as told"));
      core.ToManager([car = s.car_id, v](ParkingManager& m) { m.OnStopping(car, v); });
      return Status::Ok();
    }
    case v1::CarReport::kException:
      return ApplyException(core, s, r.exception());
    case v1::CarReport::kBattery: {
      VALET_RETURN_IF_ERROR(CheckBattery(r.battery().battery()));
      core.sessions().Touch(s.session_id,
                            [&](CarSession& cs) { cs.battery = r.battery().battery(); });
      core.ToManager([car = s.car_id, b = r.battery().battery()](ParkingManager& m) {
        m.OnBattery(car, b);
      });
      return Status::Ok();
    }
    case v1::CarReport::REPORT_NOT_SET:
      break;
  }
  return Status::InvalidArgument("empty report: set one of pose, arrived, departed, exception, "
                                 "battery, heartbeat, stopping_at");
}

// Audit rows about one car's refused hellos: one per cause per minute.
constexpr auto kRefusalAuditEvery = std::chrono::seconds(60);

// One live process per car (fleet.proto, Drive): OK when this hello may
// open the car's session, else why not. REQUIRES: the car's hello lock.
Status CheckClaim(RpcCore& core, const v1::Hello& hello) {
  const std::string& car = hello.car_id();
  if (auto why = core.sessions().ReplacedBy(car, hello.instance_id())) {
    return Status::Aborted("this process of " + car + " (instance " +
                           QuoteForMessage(hello.instance_id()) + ") was " + *why +
                           "; it must stop, not reconnect: one process drives one car");
  }
  const auto timeout = std::chrono::duration_cast<SteadyClock::duration>(
      std::chrono::duration<double>(core.lot().policy().heartbeat_timeout_s));
  const std::optional<CarSession> live = core.sessions().Live(car, timeout);
  if (!live) return Status::Ok();  // nobody drives it now: a resync decides (rules.h, P1)
  // Its own reconnect (the server has not seen the old stream end yet).
  if (!hello.instance_id().empty() && hello.instance_id() == live->instance_id) {
    return Status::Ok();
  }
  // The same robot on the vertex the car stands on: the car restarted; the
  // new process takes over and the old stream is ended.
  if (live->robot_id == hello.robot_id() && live->vertex == hello.vertex_id()) {
    return Status::Ok();
  }
  const auto ago = std::chrono::duration_cast<std::chrono::milliseconds>(SteadyClock::now() -
                                                                         live->last_report);
  const std::string robot = std::to_string(hello.robot_id());
  const std::string vertex = std::to_string(hello.vertex_id());
  const std::string cause = "robot=" + robot + " vertex=" + vertex + " live_session=" +
                            live->session_id;
  if (core.sessions().ShouldAuditRefusal(car, cause, kRefusalAuditEvery)) {
    const std::optional<VertexId> at =
        core.lot().Contains(hello.vertex_id()) ? std::optional(hello.vertex_id()) : std::nullopt;
    Status audited =
        core.ledger().Record(AuditKind::kDuplicateRefused, car, at,
                             "robot=" + robot + " live_robot=" + std::to_string(live->robot_id) +
                                 " live_vertex=" + std::to_string(live->vertex) +
                                 " live_epoch=" + std::to_string(live->epoch));
    if (!audited.ok()) {
      spdlog::error("event=audit_failed car={} why=\"{}\"", car, audited.message());
    }
    spdlog::warn("event=duplicate_refused car={} robot={} vertex={} live_robot={} live_vertex={}",
                 car, robot, vertex, live->robot_id, live->vertex);
  }
  return Status::AlreadyExists(
      car + " already has a live session: robot " + std::to_string(live->robot_id) +
      " on vertex " + std::to_string(live->vertex) + " (epoch " + std::to_string(live->epoch) +
      ", last report " + std::to_string(ago.count()) + " ms ago); this hello is from robot " +
      robot + " on vertex " + vertex +
      ". One process drives one car: stop the other process or fix --car/--robot; an operator "
      "can hand the car to a new process with Admin.TakeOverCar (valetctl takeover " + car + ")");
}

void Welcome(RpcCore& core, const Session& session, DriveOutbox& out,
             const std::string& session_id) {
  v1::ServerCommand cmd;
  v1::Welcome* w = cmd.mutable_welcome();
  w->set_session_id(session_id);
  w->set_epoch(session.epoch);
  w->set_resumed(session.resumed);
  w->set_vertex_id(session.vertex);
  ToProto(core.lot().policy(), w->mutable_policy());
  w->set_heartbeat_interval_ms(
      static_cast<std::int64_t>(core.lot().policy().heartbeat_timeout_s * 1000 / 3));
  if (session.resumed) {
    const LedgerSnapshot snap = core.ledger().Snapshot();
    for (const GrantRecord& g : snap.active_grants) {
      if (g.car_id == session.car_id) ToProto(g, snap.holds, w->mutable_grant());
    }
  }
  out.Greet(std::move(cmd));
}

// One Drive stream. Shared, not owned by gRPC: the CallWorkers and the
// outbox's transport keep it (gRPC's OnDone only drops its own reference),
// so a report handled after the call ended, or a write racing its finish,
// never reaches a freed reactor. The outbox decides when the call finishes
// once the session is open; before that, the hello's refusal does.
class DriveCall final : public grpc::ServerBidiReactor<v1::CarReport, v1::ServerCommand>,
                        public std::enable_shared_from_this<DriveCall> {
 public:
  DriveCall(RpcCore& core, grpc::CallbackServerContext* context,
            std::optional<std::string> certified_car)
      : core_(core), call_(core), context_(context), certified_car_(std::move(certified_car)) {}

  void Begin(std::shared_ptr<DriveCall> self) {
    self_ = std::move(self);
    if (core_.draining()) return Finish(ToGrpc(core_.AcceptingWork()));
    StartRead(&report_);
  }

  void OnReadDone(bool ok) override {
    // Poses and heartbeats, nine reports in ten at 10 Hz, only touch the
    // session registry: handled right here, because nothing in them waits.
    // Queued behind them on the workers, 1,000 cars' arrivals and
    // reservations waited for 10,000 poses a second (issue 15).
    if (ok && outbox_ != nullptr && SessionOnly(report_) &&
        core_.sessions().Touch(session_.session_id)) {
      return Apply(/*on_worker=*/false);
    }
    core_.workers().Post([self = shared_from_this(), ok] {
      if (ok) {
        self->Handle();
      } else {
        self->End();
      }
    });
  }
  void OnWriteDone(bool ok) override { outbox_->WriteDone(ok); }
  void OnDone() override { self_.reset(); }

 private:
  static bool SessionOnly(const v1::CarReport& r) {
    return r.report_case() == v1::CarReport::kPose ||
           r.report_case() == v1::CarReport::kHeartbeat;
  }

  void Handle() {
    if (!outbox_) return Hello();
    if (!core_.sessions().Touch(session_.session_id)) return End();  // fenced or lost meanwhile
    Apply(/*on_worker=*/true);
  }

  // Off a worker, nothing here may block: End (which may quarantine the
  // car in the ledger) is then posted to the workers. An arrival or a
  // departure goes on once its commit lands, on the ledger's writer thread
  // (fleet_handlers.h), so not on a worker.
  void Apply(bool on_worker) {
    switch (report_.report_case()) {
      case v1::CarReport::kArrived:
        return ReportArrival(core_, session_, report_.arrived().vertex_id(),
                             [self = shared_from_this()](const Result<bool>& arrived) {
                               self->Applied(arrived.status(), /*on_worker=*/false);
                             });
      case v1::CarReport::kDeparted:
        return ReportDeparture(core_, session_, report_.departed().vertex_id(),
                               [self = shared_from_this()](const Status& departed) {
                                 self->Applied(departed, /*on_worker=*/false);
                               });
      default:
        return Applied(ApplyReport(core_, session_, report_), on_worker);
    }
  }

  // The next report is read only now, so one stream's reports stay in order.
  void Applied(const Status& applied, bool on_worker) {
    if (!applied.ok()) {
      const std::string_view name = ReportName(report_.report_case());
      spdlog::warn("event=report_rejected car={} report={} why=\"{}\"", session_.car_id, name,
                   applied.message());
      v1::ServerCommand cmd;
      cmd.mutable_rejected()->set_code(static_cast<int>(applied.code()));
      cmd.mutable_rejected()->set_message(applied.message());
      cmd.mutable_rejected()->set_report(std::string(name));
      outbox_->Push(std::move(cmd));
    }
    ReadNext(on_worker);
  }

  void ReadNext(bool on_worker) {
    // Finished meanwhile (the session was replaced or lost): no read is
    // pending, so its end is handled here.
    if (outbox_->WhileOpen([this] { StartRead(&report_); })) return;
    if (on_worker) return End();
    core_.workers().Post([self = shared_from_this()] { self->End(); });
  }

  void Hello();
  void End();

  RpcCore& core_;
  RpcCore::CallScope call_;  // a drain waits for the stream
  grpc::CallbackServerContext* const context_;
  const std::optional<std::string> certified_car_;
  std::shared_ptr<DriveCall> self_;  // gRPC's reference, until OnDone
  // Read and written by one thread at a time (a worker, or gRPC's own for
  // a pose or heartbeat): the next read starts only after the last report
  // was handled.
  v1::CarReport report_;
  std::shared_ptr<DriveOutbox> outbox_;  // set by the hello; then never reset
  CarSession session_;
  bool ended_ = false;
};

void DriveCall::Hello() {
  if (!report_.has_hello()) {
    return Finish({grpc::StatusCode::INVALID_ARGUMENT,
                   "the first Drive message must be hello (car id, robot id, battery, vertex); "
                   "got " + std::string(ReportName(report_.report_case()))});
  }
  const v1::Hello hello = report_.hello();
  if (Status bad = CheckHello(hello); !bad.ok()) return Finish(ToGrpc(bad));
  // Before Attach: a car may open a session only as the car its certificate names.
  if (Status denied = CheckCarIdentity(certified_car_, hello.car_id()); !denied.ok()) {
    spdlog::warn("event=drive_refused car={} peer={} why=\"{}\"", hello.car_id(), context_->peer(),
                 denied.message());
    return Finish(ToGrpc(denied));
  }
  // From the claim check to Open, no other hello of this car is decided.
  std::unique_lock hello_lock = core_.sessions().LockHello(hello.car_id());
  if (Status claim = CheckClaim(core_, hello); !claim.ok()) {
    if (claim.code() != Code::kAlreadyExists) {  // those are logged once per cause
      spdlog::warn("event=drive_refused car={} why=\"{}\"", hello.car_id(), claim.message());
    }
    return Finish(ToGrpc(claim));
  }
  auto attached = core_.ledger().Attach(hello.car_id(), hello.vertex_id(), hello.robot_id());
  if (!attached.ok()) {
    spdlog::warn("event=drive_refused car={} vertex={} why=\"{}\"", hello.car_id(),
                 hello.vertex_id(), attached.status().message());
    return Finish(ToGrpc(attached.status()));
  }
  if (!attached->in_doubt.empty()) {
    std::string doubt;
    for (VertexId v : attached->in_doubt) doubt += (doubt.empty() ? "" : ",") + std::to_string(v);
    spdlog::warn("event=in_doubt car={} vertices={} why=\"resynced on {} without leaving them; "
                 "they stay quarantined until an operator force-releases them\"",
                 hello.car_id(), doubt, attached->vertex);
    core_.PublishCarEvent(hello.car_id(), "in_doubt",
                          "vertices=" + doubt + " resynced_on=" + std::to_string(attached->vertex));
  }
  // The outbox ends the call from here on. Its transport keeps the call
  // alive while it uses it, and is never used once the call has finished.
  std::weak_ptr<DriveCall> weak = weak_from_this();
  DriveOutbox::Transport transport;
  transport.start_write = [weak](const v1::ServerCommand* command) {
    if (auto self = weak.lock()) self->StartWrite(command);
  };
  transport.finish = [weak](const grpc::Status& status) {
    if (auto self = weak.lock()) self->Finish(status);
  };
  outbox_ = std::make_shared<DriveOutbox>(std::move(transport));
  session_.car_id = hello.car_id();
  session_.session_id = SessionRegistry::NewSessionId();
  session_.epoch = attached->epoch;
  session_.robot_id = hello.robot_id();
  session_.instance_id = hello.instance_id();
  session_.battery = hello.battery();
  session_.vertex = attached->vertex;
  session_.sink = outbox_;
  auto replaced = core_.sessions().Open(session_);
  hello_lock.unlock();
  if (!replaced.ok()) {
    // Nobody else has the outbox and nothing was written: the refusal ends
    // the call, and there is no session for End to close.
    ended_ = true;
    return Finish(ToGrpc(replaced.status()));
  }
  // The older stream of this car is fenced: its epoch is stale now.
  if (*replaced) (*replaced)->Cancel();
  // The manager hears of the car before the car hears its welcome, so an
  // operator acting on the welcomed car is handled after its entry.
  core_.ToManager([car = session_.car_id, epoch = session_.epoch, vertex = session_.vertex,
                   battery = session_.battery, resumed = attached->resumed](ParkingManager& m) {
    m.OnEntered(car, epoch, vertex, battery, resumed);
  });
  Welcome(core_, *attached, *outbox_, session_.session_id);
  core_.PublishCarEvent(session_.car_id, "connected",
                        "session=" + session_.session_id + " epoch=" +
                            std::to_string(session_.epoch) + " vertex=" +
                            std::to_string(session_.vertex) +
                            " resumed=" + (attached->resumed ? "1" : "0"));
  ReadNext(/*on_worker=*/true);
}

void DriveCall::End() {
  if (ended_) return;
  ended_ = true;
  if (!outbox_) {
    // The stream ended before its hello. A car that half-closed still reads
    // the status: tell it what it missed. A cancelled call hears nothing, so
    // CANCELLED is only for the log.
    if (context_->IsCancelled()) {
      return Finish({grpc::StatusCode::CANCELLED, "the stream was cancelled before its hello"});
    }
    return Finish({grpc::StatusCode::INVALID_ARGUMENT,
                   "the stream closed before its hello; send hello first (car id, robot id, "
                   "battery, vertex)"});
  }
  outbox_->Close();
  const auto latest = core_.sessions().FindCar(session_.car_id);
  const bool handed_over =
      latest && latest->session_id == session_.session_id && latest->handed_over;
  // Still the car's session and nobody declared it lost: the stream dropped
  // under a car that may be driving. Its holds stay blocked (quarantine).
  // While draining, or once the lot's ordered shutdown told every car to
  // shut down, the server itself ends streams; the restarted server gives
  // every car a heartbeat timeout to come back. A car handed over to its
  // user is driven away: the parking manager lets it leave instead.
  if (core_.sessions().Close(session_.session_id) && !core_.draining()) {
    if (!handed_over && !core_.lot_stopped()) {
      Status q = core_.ledger().Quarantine(session_.car_id, session_.epoch, "stream closed");
      if (q.ok()) {
        core_.PublishCarEvent(session_.car_id, "lost", "reason=stream_closed");
      } else if (q.code() == Code::kAborted) {
        // The car said hello again between our Close and the quarantine.
        spdlog::info("event=quarantine_skipped car={} why=\"{}\"", session_.car_id, q.message());
      } else {
        spdlog::error("event=quarantine_failed car={} why=\"{}\"", session_.car_id, q.message());
      }
    }
    core_.ToManager([car = session_.car_id, epoch = session_.epoch](ParkingManager& m) {
      m.OnSessionEnded(car, epoch, "stream closed");
    });
  }
}

}  // namespace

grpc::ServerBidiReactor<v1::CarReport, v1::ServerCommand>* StartDrive(
    RpcCore& core, grpc::CallbackServerContext* context,
    std::optional<std::string> certified_car) {
  auto call = std::make_shared<DriveCall>(core, context, std::move(certified_car));
  DriveCall* reactor = call.get();
  reactor->Begin(std::move(call));
  return reactor;
}

}  // namespace valet::rpc
