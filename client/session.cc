#include "client/session.h"

#include "common/random_id.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <random>

namespace valet::car {
namespace {

using std::chrono::milliseconds;
using std::chrono::system_clock;

std::string Describe(const grpc::Status& s) {
  return std::to_string(static_cast<int>(s.error_code())) + " " + s.error_message();
}

}  // namespace

std::optional<Refusal> RefusalOf(const grpc::Status& status) {
  switch (status.error_code()) {
    case grpc::StatusCode::PERMISSION_DENIED:
      return Refusal{3, "PERMISSION_DENIED", status.error_message()};
    case grpc::StatusCode::UNAUTHENTICATED:
      return Refusal{3, "UNAUTHENTICATED", status.error_message()};
    case grpc::StatusCode::ALREADY_EXISTS:
      return Refusal{4, "ALREADY_EXISTS", status.error_message()};
    case grpc::StatusCode::ABORTED:
      return Refusal{5, "ABORTED", status.error_message()};
    default:
      return std::nullopt;
  }
}

LotPolicy PolicyFromProto(const v1::Policy& p) {
  return LotPolicy{.battery_charged = p.battery_charged(),
                   .obstruction_timeout_s = p.obstruction_timeout_s(),
                   .vertex_radius = p.vertex_radius(),
                   .ir_obstruction_threshold = p.ir_obstruction_threshold(),
                   .max_wheel_speed = p.max_wheel_speed(),
                   // 0: a server older than the field; its lots use the radius.
                   .max_deviation = p.max_deviation() > 0 ? p.max_deviation()
                                                          : p.vertex_radius()};
}

Result<LotMap> FetchLot(const std::shared_ptr<grpc::Channel>& channel, milliseconds timeout) {
  auto fleet = v1::Fleet::NewStub(channel);
  grpc::ClientContext ctx;
  ctx.set_deadline(system_clock::now() + timeout);
  v1::GetMapReply reply;
  const grpc::Status s = fleet->GetMap(&ctx, v1::GetMapRequest{}, &reply);
  if (!s.ok()) {
    const std::string why = "Fleet.GetMap: " + Describe(s);
    // Only a server not up yet (or too slow) is worth waiting for; a
    // refused certificate or a server without GetMap answers the same
    // to every retry.
    if (s.error_code() == grpc::StatusCode::UNAVAILABLE ||
        s.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED) {
      return Status::Unavailable(why);
    }
    return Status::FailedPrecondition(why);
  }
  LotMap lot;
  lot.policy = PolicyFromProto(reply.policy());
  for (const v1::MapVertex& v : reply.vertices()) {
    lot.vertices[v.vertex_id()] =
        LotVertex{Eigen::Vector2d(v.x(), v.y()), v.role() == v1::ROLE_CHARGING};
  }
  if (lot.vertices.empty()) return Status::FailedPrecondition("the server's lot has no vertex");
  return lot;
}

Session::Session(std::shared_ptr<grpc::Channel> channel, SessionOptions options)
    : channel_(std::move(channel)),
      options_(std::move(options)),
      instance_id_(RandomHexId()),
      fleet_(v1::Fleet::NewStub(channel_)),
      backoff_(options_.initial_backoff) {
  stream_thread_ = std::thread([this] { RunStream(); });
  writer_thread_ = std::thread([this] { RunWriter(); });
}

Session::~Session() { Stop(); }

void Session::Stop() {
  {
    std::lock_guard lock(mu_);
    if (stopping_ && !stream_thread_.joinable()) return;
    stopping_ = true;
    if (stream_context_ != nullptr) stream_context_->TryCancel();
    if (reserve_context_ != nullptr) reserve_context_->TryCancel();
  }
  cv_.notify_all();
  if (stream_thread_.joinable()) stream_thread_.join();
  if (writer_thread_.joinable()) writer_thread_.join();
  if (reserve_thread_.joinable()) reserve_thread_.join();
}

void Session::SetHello(std::optional<HelloInfo> hello) {
  {
    std::lock_guard lock(mu_);
    const bool had = hello_.has_value();
    hello_ = hello;
    if (had || !hello) return;  // only "now standing" can unblock a reconnect
  }
  cv_.notify_all();
}

void Session::Send(v1::CarReport report) {
  {
    std::lock_guard lock(mu_);
    if (stream_ == nullptr) return;
    outbox_.push_back({Outgoing::Kind::kReport, std::move(report), 0});
  }
  cv_.notify_all();
}

void Session::ReportArrival(VertexId vertex) {
  {
    std::lock_guard lock(mu_);
    if (stream_ == nullptr) return;
    outbox_.push_back({Outgoing::Kind::kArrival, {}, vertex});
  }
  cv_.notify_all();
}

void Session::ReleaseVertex(VertexId vertex) {
  {
    std::lock_guard lock(mu_);
    if (stream_ == nullptr) return;
    outbox_.push_back({Outgoing::Kind::kRelease, {}, vertex});
  }
  cv_.notify_all();
}

void Session::ReserveTarget(VertexId target) {
  std::lock_guard lock(mu_);
  if (reserving_ || stopping_) return;
  reserving_ = true;
  if (reserve_thread_.joinable()) reserve_thread_.join();  // a finished one
  reserve_thread_ = std::thread([this, target] { RunReserve(target); });
}

std::vector<SessionEvent> Session::TakeEvents() {
  std::lock_guard lock(mu_);
  std::vector<SessionEvent> taken(std::make_move_iterator(events_.begin()),
                                  std::make_move_iterator(events_.end()));
  events_.clear();
  return taken;
}

bool Session::connected() const {
  std::lock_guard lock(mu_);
  return stream_ != nullptr;
}

void Session::Deliver(SessionEvent event) {
  std::lock_guard lock(mu_);
  events_.push_back(std::move(event));
}

void Session::RunStream() {
  bool warned = false;  // one log line per outage, not per attempt
  while (true) {
    HelloInfo hello;
    {
      std::unique_lock lock(mu_);
      cv_.wait(lock, [&] { return stopping_ || hello_.has_value(); });
      if (stopping_) return;
      hello = *hello_;
    }
    bool welcomed = false;
    grpc::Status ended;
    const std::string why = Connect(hello, &welcomed, &ended);
    {
      std::lock_guard lock(mu_);
      if (stopping_) return;
    }
    // Who the car is or what it presents is wrong, another process drives
    // this car, or this process was replaced: every retry would hear the
    // same, so the session stops for good (refused()). Retrying would spin
    // on a refused certificate, and two processes of one car would keep
    // replacing each other.
    if (const std::optional<Refusal> refusal = welcomed ? std::nullopt : RefusalOf(ended)) {
      spdlog::error("event=refused car={} code={} exit={} why=\"{}\" retrying cannot help",
                    options_.car_id, refusal->code, refusal->exit_code, refusal->message);
      {
        std::lock_guard lock(mu_);
        refused_ = refusal;
      }
      cv_.notify_all();
      return;
    }
    if (welcomed) {
      spdlog::warn("event=server_lost car={} why=\"{}\"", options_.car_id, why);
      Deliver({SessionEvent::Kind::kDisconnected, {}, {}, why});
      warned = true;
    } else if (!warned) {
      spdlog::warn("event=server_unreachable car={} why=\"{}\" retrying", options_.car_id, why);
      warned = true;
    } else {
      spdlog::debug("event=reconnect_failed car={} why=\"{}\"", options_.car_id, why);
    }
    if (welcomed) warned = false;
    {
      std::unique_lock lock(mu_);
      cv_.wait_for(lock, backoff_, [&] { return stopping_; });
      if (stopping_) return;
    }
    backoff_ = std::min(backoff_ * 2, options_.max_backoff);
  }
}

std::optional<Refusal> Session::refused() const {
  std::lock_guard lock(mu_);
  return refused_;
}

std::string Session::Connect(const HelloInfo& hello, bool* welcomed, grpc::Status* ended) {
  grpc::ClientContext context;
  {
    std::lock_guard lock(mu_);
    if (stopping_) return "stopping";
    stream_context_ = &context;
  }
  std::unique_ptr<Stream> stream = fleet_->Drive(&context);
  v1::CarReport first;
  v1::Hello* h = first.mutable_hello();
  h->set_car_id(options_.car_id);
  h->set_robot_id(options_.robot_id);
  h->set_battery(hello.battery);
  h->set_vertex_id(hello.vertex);
  h->set_instance_id(instance_id_);
  v1::ServerCommand command;
  const bool greeted = stream->Write(first) && stream->Read(&command);
  if (greeted && command.has_welcome()) {
    const v1::Welcome& w = command.welcome();
    {
      std::lock_guard write_lock(write_mu_);
      std::lock_guard lock(mu_);
      stream_ = stream.get();
      session_id_ = w.session_id();
      epoch_ = w.epoch();
      heartbeat_interval_ = milliseconds(std::max<std::int64_t>(50, w.heartbeat_interval_ms()));
      outbox_.clear();
    }
    *welcomed = true;
    backoff_ = options_.initial_backoff;
    spdlog::info("event=welcome car={} vertex={} epoch={} resumed={}{}", options_.car_id,
                 w.vertex_id(), w.epoch(), w.resumed(),
                 w.has_grant() ? " grant=" + std::to_string(w.grant().grant_id()) : "");
    Deliver({SessionEvent::Kind::kCommand, command, {}, {}});
    while (stream->Read(&command)) Deliver({SessionEvent::Kind::kCommand, command, {}, {}});
  }
  {
    // No Write is in flight once the writer thread cannot see the stream.
    std::lock_guard write_lock(write_mu_);
    std::lock_guard lock(mu_);
    stream_ = nullptr;
    outbox_.clear();
  }
  stream->WritesDone();
  const grpc::Status status = stream->Finish();
  *ended = status;
  {
    std::lock_guard lock(mu_);
    stream_context_ = nullptr;
  }
  if (greeted && !*welcomed) return "the first command was not a welcome";
  return status.ok() ? std::string("the server ended the stream") : Describe(status);
}

void Session::RunWriter() {
  std::unique_lock lock(mu_);
  while (!stopping_) {
    if (outbox_.empty()) {
      const bool woken = cv_.wait_for(lock, heartbeat_interval_,
                                      [&] { return stopping_ || !outbox_.empty(); });
      if (stopping_) break;
      if (!woken) {
        if (stream_ == nullptr) continue;
        v1::CarReport beat;
        beat.mutable_heartbeat();
        outbox_.push_back({Outgoing::Kind::kReport, std::move(beat), 0});
      }
    }
    Outgoing out = std::move(outbox_.front());
    outbox_.pop_front();
    lock.unlock();
    Write(out);
    lock.lock();
  }
}

void Session::Write(Outgoing& out) {
  if (out.kind == Outgoing::Kind::kReport) {
    std::lock_guard write_lock(write_mu_);
    Stream* stream = nullptr;
    {
      std::lock_guard lock(mu_);
      stream = stream_;
    }
    // A failed Write means the stream broke; the stream thread sees it too.
    if (stream != nullptr) stream->Write(out.report);
    return;
  }
  std::string session;
  std::int64_t epoch = 0;
  {
    std::lock_guard lock(mu_);
    if (stream_ == nullptr) return;
    session = session_id_;
    epoch = epoch_;
  }
  grpc::ClientContext context;
  context.set_deadline(system_clock::now() + options_.call_timeout);
  grpc::Status status;
  const char* what = "";
  if (out.kind == Outgoing::Kind::kArrival) {
    what = "ReportArrival";
    v1::ReportArrivalRequest request;
    request.set_session_id(session);
    request.set_epoch(epoch);
    request.set_vertex_id(out.vertex);
    v1::ReportArrivalReply reply;
    status = fleet_->ReportArrival(&context, request, &reply);
  } else {
    what = "ReleaseVertex";
    v1::ReleaseVertexRequest request;
    request.set_session_id(session);
    request.set_epoch(epoch);
    request.set_vertex_id(out.vertex);
    v1::ReleaseVertexReply reply;
    status = fleet_->ReleaseVertex(&context, request, &reply);
  }
  if (!status.ok()) {
    spdlog::warn("event=report_refused car={} call={} vertex={} why=\"{}\"", options_.car_id, what,
                 out.vertex, Describe(status));
  }
}

void Session::RunReserve(VertexId target) {
  grpc::ClientContext context;
  v1::ReservePathRequest request;
  {
    std::lock_guard lock(mu_);
    reserve_context_ = &context;
    request.set_session_id(session_id_);
    request.set_epoch(epoch_);
  }
  context.set_deadline(system_clock::now() + options_.reserve_timeout);
  request.set_target_vertex_id(target);
  request.set_wait(true);
  v1::ReservePathReply reply;
  const grpc::Status status = fleet_->ReservePath(&context, request, &reply);
  // One critical section: ReserveTarget joins this thread under mu_.
  std::lock_guard lock(mu_);
  reserve_context_ = nullptr;
  reserving_ = false;
  if (status.ok()) {
    events_.push_back({SessionEvent::Kind::kGranted, {}, reply.grant(), {}});
  } else {
    events_.push_back({SessionEvent::Kind::kReserveFailed, {}, {},
                       "ReservePath to " + std::to_string(target) + ": " + Describe(status)});
  }
}

}  // namespace valet::car
