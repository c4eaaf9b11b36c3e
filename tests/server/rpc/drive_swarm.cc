#include "tests/server/rpc/drive_swarm.h"

namespace valet::testing {

namespace {
constexpr int kCarsPerChannel = 100;  // a few connections, as many clients would open
}  // namespace

void DriveSwarm::Counts::Bump(std::atomic<int>& counter) {
  {
    std::lock_guard lock(mu);
    ++counter;
  }
  cv.notify_all();
}

// One stream. Writes are started from the pose thread and from reactions,
// one at a time (`writing_`); a hold keeps OnDone from running while the
// pose thread may still start one.
class DriveSwarm::Car final : public grpc::ClientBidiReactor<v1::CarReport, v1::ServerCommand> {
 public:
  Car(Counts& counts, std::string id, std::int32_t vertex, double battery, bool close_on_shutdown)
      : counts_(counts), close_on_shutdown_(close_on_shutdown) {
    hello_.mutable_hello()->set_car_id(std::move(id));
    hello_.mutable_hello()->set_vertex_id(vertex);
    hello_.mutable_hello()->set_battery(battery);
    pose_.mutable_pose()->set_x(1);
    pose_.mutable_pose()->set_y(1);
  }

  void Start(v1::Fleet::Stub& stub) {
    stub.async()->Drive(&context_, this);
    AddHold();
    writing_ = true;
    StartWrite(&hello_);
    StartRead(&in_);
    StartCall();
  }

  // A pose, unless the last write is still going or the car is done.
  void Pose() {
    {
      std::lock_guard lock(mu_);
      if (!welcomed_ || writing_ || stopped_) return;
      writing_ = true;
    }
    StartWrite(&pose_);
    counts_.poses.fetch_add(1, std::memory_order_relaxed);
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
      }
      counts_.Bump(counts_.welcomed);
    }
    if (in_.has_shutdown()) {
      counts_.Bump(counts_.told_shutdown);
      if (close_on_shutdown_) HalfClose();
    }
    StartRead(&in_);
  }

  void OnDone(const grpc::Status& /*status*/) override {
    counts_.Bump(counts_.ended);
    std::lock_guard lock(mu_);
    done_ = true;
    done_cv_.notify_all();
  }

 private:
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

  Counts& counts_;
  const bool close_on_shutdown_;
  grpc::ClientContext context_;
  v1::CarReport hello_;
  v1::CarReport pose_;
  v1::ServerCommand in_;  // touched only by the read reactions
  std::mutex mu_;
  std::condition_variable done_cv_;
  bool welcomed_ = false;  // guarded by mu_, as are the flags below
  bool writing_ = false;
  bool stopped_ = false;   // no more writes: the stream ended or the car closes
  bool closing_ = false;
  bool closed_ = false;    // WritesDone started
  bool released_ = false;
  bool done_ = false;
};

DriveSwarm::DriveSwarm(Options options) : options_(std::move(options)) {}

DriveSwarm::~DriveSwarm() {
  {
    std::lock_guard lock(mu_);
    stopping_ = true;
  }
  cv_.notify_all();
  if (poser_.joinable()) poser_.join();
  for (auto& car : cars_) car->Cancel();
  for (auto& car : cars_) car->AwaitDone();
}

void DriveSwarm::Start() {
  std::vector<std::unique_ptr<v1::Fleet::Stub>> stubs;
  for (int i = 0; i < options_.cars; ++i) {
    if (i % kCarsPerChannel == 0) {
      grpc::ChannelArguments args;
      args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);  // a connection of its own
      stubs.push_back(v1::Fleet::NewStub(grpc::CreateCustomChannel(
          options_.address, grpc::InsecureChannelCredentials(), args)));
    }
    cars_.push_back(std::make_unique<Car>(counts_, options_.prefix + std::to_string(i),
                                          options_.first_vertex + i, options_.battery,
                                          options_.close_on_shutdown && i % 2 == 1));
    cars_.back()->Start(*stubs.back());
  }
  stubs_ = std::move(stubs);
  poser_ = std::thread([this] { PoseLoop(); });
}

bool DriveSwarm::Await(const std::atomic<int>& counter, int n, std::chrono::milliseconds timeout) {
  std::unique_lock lock(counts_.mu);
  return counts_.cv.wait_for(lock, timeout, [&] { return counter.load() >= n; });
}

void DriveSwarm::PoseLoop() {
  std::unique_lock lock(mu_);
  while (!cv_.wait_for(lock, options_.pose_every, [&] { return stopping_; })) {
    lock.unlock();
    for (auto& car : cars_) car->Pose();
    lock.lock();
  }
}

}  // namespace valet::testing
