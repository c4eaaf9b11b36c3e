#include "support/swarm.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>
#include <utility>

namespace valet::support {

namespace {
constexpr int kCarsPerChannel = 100;  // a few connections, as many clients would open
constexpr std::size_t kErrorSamples = 10;
using Clock = std::chrono::steady_clock;

std::string Describe(const grpc::Status& s) {
  return std::to_string(static_cast<int>(s.error_code())) + " " + s.error_message();
}
}  // namespace

void DriveSwarm::Counts::Bump(std::atomic<int>& counter) {
  {
    std::lock_guard lock(mu);
    ++counter;
  }
  cv.notify_all();
}

void DriveSwarm::Counts::Error(const std::string& what) {
  errors.fetch_add(1, std::memory_order_relaxed);
  std::lock_guard lock(mu);
  if (error_samples.size() < kErrorSamples) error_samples.push_back(what);
}

// One car: its Drive stream and its legs. Stream writes are started from the
// pose thread and from reactions, one at a time (`writing_`); a hold keeps
// OnDone from running while the pose thread may still start one. Unary calls
// (ReservePath, ReportArrival, ReleaseVertex) run one at a time per car, each
// started by the pose thread or by the previous call's callback.
class DriveSwarm::Car final : public grpc::ClientBidiReactor<v1::CarReport, v1::ServerCommand> {
 public:
  Car(DriveSwarm& swarm, int index, std::string id, std::int32_t vertex, bool close_on_shutdown)
      : swarm_(swarm), counts_(swarm.counts_), index_(index), close_on_shutdown_(close_on_shutdown),
        vertex_(vertex) {
    hello_.mutable_hello()->set_car_id(std::move(id));
    hello_.mutable_hello()->set_vertex_id(vertex);
    hello_.mutable_hello()->set_battery(swarm.options_.battery);
  }

  void Start(v1::Fleet::Stub& stub) {
    stub_ = &stub;
    stub.async()->Drive(&context_, this);
    AddHold();
    writing_ = true;
    StartWrite(&hello_);
    StartRead(&in_);
    StartCall();
  }

  // The pose thread's tick: moves the car along its grant, starts the next
  // call when one is due, and writes a pose unless the last write is still
  // going or the car is done.
  void Tick(Clock::time_point now, bool drive) {
    enum class Next { kNothing, kReserve, kArrive } next = Next::kNothing;
    std::size_t leg = 0;
    {
      std::lock_guard lock(mu_);
      if (!welcomed_ || stopped_) return;
      if (phase_ == Phase::kDriving) {
        const std::int32_t to = grant_.path(edge_ + 1);
        if (Claimed(to)) {
          edge_start_ = now;  // stand at the vertex before the claim until it is cleared
        } else if (now - edge_start_ >= swarm_.options_.edge_time) {
          phase_ = Phase::kReporting;
          next = Next::kArrive;
        }
      } else if (phase_ == Phase::kStanding && drive && !legs().empty() && !stopping_) {
        phase_ = Phase::kReserving;
        next = Next::kReserve;
        leg = leg_ % legs().size();
      }
      SetPose(now);
    }
    if (next == Next::kReserve) StartReserve(legs()[leg], /*drive=*/true);
    if (next == Next::kArrive) StartArrive();
    WritePose();
  }

  // A ReservePath outside the legs (the car only counts the answer).
  bool ReserveOnce(const Leg& path) {
    {
      std::lock_guard lock(mu_);
      if (!welcomed_ || stopping_ || phase_ != Phase::kStanding) return false;
      phase_ = Phase::kReserving;
    }
    StartReserve(path, /*drive=*/false);
    return true;
  }

  // No new calls; a waiting ReservePath is cancelled.
  void Stop() {
    std::lock_guard lock(mu_);
    stopping_ = true;
    if (reserve_context_ != nullptr) reserve_context_->TryCancel();
  }

  void Cancel() { context_.TryCancel(); }

  void AwaitDone() {
    std::unique_lock lock(mu_);
    done_cv_.wait(lock, [&] { return done_; });
  }

  void OnWriteDone(bool ok) override {
    bool close = false;
    {
      std::lock_guard lock(mu_);
      if (ok && pose_in_flight_) counts_.poses.fetch_add(1, std::memory_order_relaxed);
      pose_in_flight_ = false;
      writing_ = false;
      if (!ok) stopped_ = true;
      if (closing_ && !closed_ && ok) {
        closed_ = writing_ = close = true;
      }
    }
    if (close) return StartWritesDone();
    MaybeRelease();
  }

  void OnWritesDoneDone(bool /*ok*/) override {
    {
      std::lock_guard lock(mu_);
      writing_ = false;
    }
    MaybeRelease();
  }

  void OnReadDone(bool ok) override {
    if (!ok) {
      {
        std::lock_guard lock(mu_);
        stopped_ = true;
      }
      return MaybeRelease();
    }
    if (in_.has_welcome()) {
      {
        std::lock_guard lock(mu_);
        welcomed_ = true;
        session_ = in_.welcome().session_id();
        epoch_ = in_.welcome().epoch();
      }
      counts_.Bump(counts_.welcomed);
    }
    if (in_.has_cleared()) {
      std::lock_guard lock(mu_);
      cleared_.insert({in_.cleared().grant_id(), in_.cleared().vertex_id()});
    }
    if (in_.has_rejected()) {
      counts_.Error(Id() + ": " + in_.rejected().report() + " rejected: " + in_.rejected().message());
    }
    if (in_.has_cut()) counts_.Error(Id() + ": grant cut: " + in_.cut().reason());
    if (in_.has_shutdown()) {
      counts_.Bump(counts_.told_shutdown);
      if (close_on_shutdown_) HalfClose();
    }
    StartRead(&in_);
  }

  void OnDone(const grpc::Status& status) override {
    bool expected = false;
    {
      std::lock_guard lock(mu_);
      expected = stopping_ || closing_;
    }
    // A stream the swarm cancelled, or one a drain ended, is no error; only
    // a stream of a driving swarm that ends while the cars still drive is.
    if (!status.ok() && !expected && swarm_.driving_.load()) {
      counts_.Error(Id() + ": Drive ended: " + Describe(status));
    }
    counts_.Bump(counts_.ended);
    std::lock_guard lock(mu_);
    done_ = true;
    done_cv_.notify_all();
  }

 private:
  // kHolding: granted by ReserveOnce; the car stays where it is.
  enum class Phase { kStanding, kReserving, kDriving, kReporting, kHolding };

  // One unary call and what it needs alive until its callback.
  template <typename Request, typename Reply>
  struct Call {
    grpc::ClientContext context;
    Request request;
    Reply reply;
    Clock::time_point sent;
  };

  const std::vector<Leg>& legs() const {
    static const std::vector<Leg> kNone;
    return swarm_.options_.legs.empty() ? kNone : swarm_.options_.legs[index_];
  }
  std::string Id() const { return hello_.hello().car_id(); }

  // REQUIRES: mu_ held.
  bool Claimed(std::int32_t vertex) const {
    for (const v1::Claim& c : grant_.claims()) {
      if (c.vertex_id() == vertex) return cleared_.count({grant_.grant_id(), vertex}) == 0;
    }
    return false;
  }

  // REQUIRES: mu_ held. Where the robot would be: on its vertex, or along
  // the edge it drives.
  void SetPose(Clock::time_point now) {
    v1::Pose* pose = pose_.mutable_pose();
    const auto at = [&](std::int32_t v) {
      auto it = swarm_.positions_.find(v);
      return it == swarm_.positions_.end() ? std::pair<double, double>{1, 1} : it->second;
    };
    if (phase_ != Phase::kDriving) {
      // Reporting: at the vertex it just reached, until the server has it there.
      const auto [x, y] = at(phase_ == Phase::kReporting ? grant_.path(edge_ + 1) : vertex_);
      pose->set_x(x);
      pose->set_y(y);
      pose->set_next_vertex_id(0);
      return;
    }
    const std::int32_t to = grant_.path(edge_ + 1);
    const auto [x0, y0] = at(grant_.path(edge_));
    const auto [x1, y1] = at(to);
    const double f = std::clamp(std::chrono::duration<double>(now - edge_start_).count() /
                                    std::chrono::duration<double>(swarm_.options_.edge_time).count(),
                                0.0, 1.0);
    pose->set_x(x0 + (x1 - x0) * f);
    pose->set_y(y0 + (y1 - y0) * f);
    double heading = std::atan2(y1 - y0, x1 - x0);
    if (heading < 0) heading += 2 * std::numbers::pi;
    pose->set_heading_rad(heading);
    pose->set_next_vertex_id(to);
  }

  void WritePose() {
    {
      std::lock_guard lock(mu_);
      if (!welcomed_ || writing_ || stopped_) return;
      writing_ = pose_in_flight_ = true;
      out_ = pose_;
    }
    StartWrite(&out_);
  }

  // Registers a call, unless the swarm stops. REQUIRES: mu_ not held.
  bool BeginCall() {
    std::lock_guard lock(mu_);
    if (stopping_) {
      phase_ = Phase::kStanding;
      return false;
    }
    swarm_.CallStarted();
    return true;
  }

  void StartReserve(const Leg& leg, bool drive) {
    if (!BeginCall()) return;
    auto* call = new Call<v1::ReservePathRequest, v1::ReservePathReply>;
    {
      std::lock_guard lock(mu_);
      call->request.set_session_id(session_);
      call->request.set_epoch(epoch_);
      reserve_context_ = &call->context;
      if (stopping_) call->context.TryCancel();
    }
    if (leg.size() == 1) {
      call->request.set_target_vertex_id(leg[0]);
    } else {
      for (std::int32_t v : leg) call->request.mutable_path()->add_vertex_ids(v);
    }
    call->request.set_wait(true);
    call->context.set_deadline(std::chrono::system_clock::now() + swarm_.options_.reserve_deadline);
    call->sent = Clock::now();
    stub_->async()->ReservePath(&call->context, &call->request, &call->reply,
                                [this, call, drive](grpc::Status status) {
                                  OnReserved(*call, status, drive);
                                  delete call;
                                  swarm_.CallEnded();
                                });
  }

  void OnReserved(Call<v1::ReservePathRequest, v1::ReservePathReply>& call, const grpc::Status& status,
                  bool drive) {
    const auto now = Clock::now();
    bool cancelled_by_us = false;
    {
      std::lock_guard lock(mu_);
      reserve_context_ = nullptr;
      cancelled_by_us = stopping_ && status.error_code() == grpc::StatusCode::CANCELLED;
      if (status.ok() && drive && !stopping_) {
        grant_ = call.reply.grant();
        edge_ = 0;
        edge_start_ = now;
        phase_ = grant_.path_size() >= 2 ? Phase::kDriving : Phase::kStanding;
      } else {
        // Not driving: a granted car stays put (the caller only counts);
        // a refused one tries its leg again at a later tick, unless its
        // session is gone (ABORTED: lost or replaced), which no retry mends.
        phase_ = status.ok() && !drive ? Phase::kHolding : Phase::kStanding;
        if (status.error_code() == grpc::StatusCode::ABORTED) stopping_ = true;
      }
    }
    {
      std::lock_guard lock(counts_.mu);
      ++counts_.reserve_codes[static_cast<int>(status.error_code())];
      if (status.ok()) {
        counts_.grant_ns.push_back(
            std::chrono::duration_cast<std::chrono::nanoseconds>(now - call.sent).count());
      }
    }
    if (status.ok()) counts_.Bump(counts_.granted);
    if (!status.ok() && !cancelled_by_us && drive) {
      counts_.Error(Id() + ": ReservePath: " + Describe(status));
    }
    counts_.Bump(counts_.reserves_ended);
  }

  // The robot entered the next vertex's radius: ReportArrival, then release
  // the vertex it left, then drive on (or reserve the next leg).
  void StartArrive() {
    if (!BeginCall()) return;
    auto* call = new Call<v1::ReportArrivalRequest, v1::ReportArrivalReply>;
    {
      std::lock_guard lock(mu_);
      call->request.set_session_id(session_);
      call->request.set_epoch(epoch_);
      call->request.set_vertex_id(grant_.path(edge_ + 1));
    }
    call->context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
    stub_->async()->ReportArrival(&call->context, &call->request, &call->reply,
                                  [this, call](grpc::Status status) {
                                    if (status.ok()) {
                                      counts_.arrivals.fetch_add(1, std::memory_order_relaxed);
                                      StartRelease();
                                    } else {
                                      Broken("ReportArrival", status);
                                    }
                                    delete call;
                                    swarm_.CallEnded();
                                  });
  }

  void StartRelease() {
    if (!BeginCall()) return;
    auto* call = new Call<v1::ReleaseVertexRequest, v1::ReleaseVertexReply>;
    {
      std::lock_guard lock(mu_);
      call->request.set_session_id(session_);
      call->request.set_epoch(epoch_);
      call->request.set_vertex_id(grant_.path(edge_));
    }
    call->context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
    stub_->async()->ReleaseVertex(&call->context, &call->request, &call->reply,
                                  [this, call](grpc::Status status) {
                                    if (status.ok()) {
                                      counts_.departures.fetch_add(1, std::memory_order_relaxed);
                                      std::lock_guard lock(mu_);
                                      ++edge_;
                                      vertex_ = grant_.path(edge_);
                                      edge_start_ = Clock::now();
                                      if (edge_ + 1 >= grant_.path_size()) {
                                        phase_ = Phase::kStanding;
                                        ++leg_;
                                      } else {
                                        phase_ = Phase::kDriving;
                                      }
                                    } else {
                                      Broken("ReleaseVertex", status);
                                    }
                                    delete call;
                                    swarm_.CallEnded();
                                  });
  }

  // A report the server refused: the car no longer knows where the server
  // has it, so it stops driving (and says why).
  void Broken(const char* what, const grpc::Status& status) {
    bool expected = false;
    {
      std::lock_guard lock(mu_);
      expected = stopping_;
      stopping_ = true;
    }
    if (!expected) counts_.Error(Id() + ": " + what + ": " + Describe(status));
  }

  void HalfClose() {
    bool now = false;
    {
      std::lock_guard lock(mu_);
      stopped_ = closing_ = true;  // no more poses
      if (!writing_ && !closed_) closed_ = writing_ = now = true;
    }
    if (now) StartWritesDone();
  }

  // The hold goes once nothing more will be written.
  void MaybeRelease() {
    {
      std::lock_guard lock(mu_);
      if (!stopped_ || writing_ || released_) return;
      released_ = true;
    }
    RemoveHold();
  }

  DriveSwarm& swarm_;
  Counts& counts_;
  const int index_;
  const bool close_on_shutdown_;
  v1::Fleet::Stub* stub_ = nullptr;
  grpc::ClientContext context_;
  v1::CarReport hello_;
  v1::ServerCommand in_;  // touched only by the read reactions
  std::mutex mu_;
  std::condition_variable done_cv_;
  // Guarded by mu_, as is everything below.
  v1::CarReport pose_;  // the latest pose
  v1::CarReport out_;   // the one being written
  bool welcomed_ = false;
  std::string session_;
  std::int64_t epoch_ = 0;
  bool writing_ = false;
  bool pose_in_flight_ = false;
  bool stopped_ = false;   // no more writes: the stream ended or the car closes
  bool stopping_ = false;  // no more calls: the swarm stops (or the car gave up)
  bool closing_ = false;
  bool closed_ = false;    // WritesDone started
  bool released_ = false;
  bool done_ = false;
  Phase phase_ = Phase::kStanding;
  std::int32_t vertex_;    // where the car stands (or last arrived)
  std::size_t leg_ = 0;    // the next leg, modulo legs().size()
  v1::Grant grant_;        // while driving
  int edge_ = 0;           // driving grant_.path(edge_) → path(edge_ + 1)
  Clock::time_point edge_start_;
  std::set<std::pair<std::int64_t, std::int32_t>> cleared_;  // (grant id, vertex)
  grpc::ClientContext* reserve_context_ = nullptr;
};

DriveSwarm::DriveSwarm(Options options) : options_(std::move(options)) {}

DriveSwarm::~DriveSwarm() {
  {
    std::lock_guard lock(mu_);
    stopping_ = true;
  }
  cv_.notify_all();
  if (poser_.joinable()) poser_.join();
  for (auto& car : cars_) car->Stop();
  {
    std::unique_lock lock(mu_);
    cv_.wait(lock, [&] { return in_flight_ == 0; });
  }
  for (auto& car : cars_) car->Cancel();
  for (auto& car : cars_) car->AwaitDone();
}

bool DriveSwarm::Start() {
  std::vector<std::unique_ptr<v1::Fleet::Stub>> stubs;
  for (int i = 0; i < options_.cars; i += kCarsPerChannel) {
    grpc::ChannelArguments args;
    args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);  // a connection of its own
    args.SetMaxReceiveMessageSize(64 << 20);             // GetMap of a big lot
    stubs.push_back(v1::Fleet::NewStub(
        grpc::CreateCustomChannel(options_.address, grpc::InsecureChannelCredentials(), args)));
  }
  if (!options_.legs.empty()) {
    if (static_cast<int>(options_.legs.size()) != options_.cars) {
      why_ = "legs: " + std::to_string(options_.legs.size()) + " cars' legs given for " +
             std::to_string(options_.cars) + " cars";
      return false;
    }
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
    v1::GetMapReply map;
    const grpc::Status s = stubs.front()->GetMap(&context, v1::GetMapRequest{}, &map);
    if (!s.ok()) {
      why_ = "GetMap: " + Describe(s);
      return false;
    }
    for (const v1::MapVertex& v : map.vertices()) positions_[v.vertex_id()] = {v.x(), v.y()};
  }
  if (!options_.vertices.empty() && static_cast<int>(options_.vertices.size()) != options_.cars) {
    why_ = "vertices: " + std::to_string(options_.vertices.size()) + " given for " +
           std::to_string(options_.cars) + " cars";
    return false;
  }
  for (int i = 0; i < options_.cars; ++i) {
    const std::int32_t vertex = options_.vertices.empty() ? options_.first_vertex + i : options_.vertices[i];
    cars_.push_back(std::make_unique<Car>(*this, i, options_.prefix + std::to_string(i), vertex,
                                          options_.close_on_shutdown && i % 2 == 1));
    cars_.back()->Start(*stubs[i / kCarsPerChannel]);
  }
  stubs_ = std::move(stubs);
  poser_ = std::thread([this] { PoseLoop(); });
  return true;
}

void DriveSwarm::StartDriving() { driving_ = true; }

bool DriveSwarm::Reserve(int car, const Leg& path) {
  if (car < 0 || car >= static_cast<int>(cars_.size())) return false;
  return cars_[car]->ReserveOnce(path);
}

bool DriveSwarm::Await(const std::atomic<int>& counter, int n, std::chrono::milliseconds timeout) {
  std::unique_lock lock(counts_.mu);
  return counts_.cv.wait_for(lock, timeout, [&] { return counter.load() >= n; });
}

long DriveSwarm::reports() const {
  return counts_.poses.load() + counts_.arrivals.load() + counts_.departures.load();
}

void DriveSwarm::CallStarted() {
  std::lock_guard lock(mu_);
  ++in_flight_;
}

void DriveSwarm::CallEnded() {
  {
    std::lock_guard lock(mu_);
    --in_flight_;
  }
  cv_.notify_all();
}

void DriveSwarm::PoseLoop() {
  const std::size_t groups = options_.in_step ? 1 : 10;
  const auto every = options_.pose_every / static_cast<int>(groups);
  std::size_t group = 0;
  std::unique_lock lock(mu_);
  while (!cv_.wait_for(lock, every, [&] { return stopping_; })) {
    lock.unlock();
    const auto now = Clock::now();
    const bool drive = driving_.load();
    for (std::size_t i = group; i < cars_.size(); i += groups) cars_[i]->Tick(now, drive);
    group = (group + 1) % groups;
    lock.lock();
  }
}

}  // namespace valet::support
