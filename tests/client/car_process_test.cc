// valet-car as a process, with a real valet-sim and valet-server: driven by
// Admin.SendCar on seed-16, watched through Admin (cars, vertices, audit)
// and through the simulator's own poses. Every wait has a deadline and ends
// as soon as its event is seen; nothing sleeps to synchronise.
#include <gtest/gtest.h>
#include <grpcpp/grpcpp.h>
#include <signal.h>

#include <atomic>
#include <cmath>
#include <mutex>
#include <thread>

#include "tests/sim_adapter/sim_process.h"
#include "tests/support/process.h"
#include "tests/support/temp_dir.h"
#include "valet/v1/admin.grpc.pb.h"

namespace valet::testing {
namespace {

using namespace std::chrono_literals;
using SystemClock = std::chrono::system_clock;

constexpr auto kLong = std::chrono::seconds(60);  // only a failing test waits this long
const std::string kLot = std::string(VALET_SOURCE_DIR) + "/lots/seed-16.toml";
constexpr double kRadius = 4.0;  // seed-16's vertex_radius

struct Sample {
  std::int64_t at_ms = 0;  // when the test received it, system clock
  dss::RobotPose pose;
};

std::int64_t NowMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             SystemClock::now().time_since_epoch()).count();
}

double Distance(const dss::RobotPose& p, double x, double y) { return std::hypot(p.x - x, p.y - y); }

// Records every pose of robot 0 the simulator broadcasts, with its arrival time.
class PoseRecorder {
 public:
  explicit PoseRecorder(uint16_t port) : client_(SimClient::Connect(port)) {
    if (client_) thread_ = std::thread([this] { Run(); });
  }
  ~PoseRecorder() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  bool connected() const { return client_.has_value(); }
  std::vector<Sample> Samples() const {
    std::lock_guard lock(mu_);
    return samples_;
  }
  std::size_t count() const {
    std::lock_guard lock(mu_);
    return samples_.size();
  }
  std::optional<Sample> Latest() const {
    std::lock_guard lock(mu_);
    if (samples_.empty()) return std::nullopt;
    return samples_.back();
  }

 private:
  void Run() {
    while (!stop_) {
      auto poses = client_->NextPoses(200ms);
      if (!poses) continue;
      const dss::RobotPose* p = poses->Find(0);
      if (p == nullptr) continue;
      std::lock_guard lock(mu_);
      samples_.push_back({NowMs(), *p});
    }
  }
  std::optional<SimClient> client_;
  std::atomic<bool> stop_{false};
  mutable std::mutex mu_;
  std::vector<Sample> samples_;
  std::thread thread_;
};

class CarProcessTest : public ::testing::Test {
 protected:
  // --tick-ms 50: simulated time runs twice as fast as wall time, and a car
  // delayed by a loaded machine still reacts within a few ticks.
  void StartAll(const std::string& law, const std::string& tick_ms = "50") {
    std::string why;
    sim_ = ChildProcess::Start({.binary = VALET_SIM_BINARY,
                                .args = {"--listen", "127.0.0.1:0", "--lot", kLot, "--spawn", "1",
                                         "--tick-ms", tick_ms},
                                .log = dir_.File("sim.log"),
                                .listening_prefix = "valet-sim listening on "},
                               &why);
    ASSERT_TRUE(sim_) << why;
    server_ = ChildProcess::Start({.binary = VALET_SERVER_BIN,
                                   .args = {"--listen", "127.0.0.1:0", "--db", dir_.File("ledger.db"),
                                            "--lot", kLot, "--log-level", "debug"},
                                   .log = dir_.File("server.log"),
                                   .listening_prefix = "valet-server listening on "},
                                  &why);
    ASSERT_TRUE(server_) << why;
    channel_ = grpc::CreateChannel(server_->address(), grpc::InsecureChannelCredentials());
    admin_ = v1::Admin::NewStub(channel_);
    sim_port_ = static_cast<uint16_t>(std::stoi(sim_->address().substr(sim_->address().find(':') + 1)));
    recorder_ = std::make_unique<PoseRecorder>(sim_port_);
    ASSERT_TRUE(recorder_->connected());
    car_ = ChildProcess::Start({.binary = VALET_CAR_BIN,
                                .args = {"--server", server_->address(), "--sim", sim_->address(),
                                         "--robot", "0", "--car", "car-0", "--control-law", law,
                                         "--log-level", "debug"},
                                .log = dir_.File("car.log"),
                                .listening_prefix = ""},
                               &why);
    ASSERT_TRUE(car_) << why;
    ASSERT_TRUE(Eventually([&] {
      auto car = FindCar("car-0");
      return car && !car->session_id().empty() && car->vertex_id() == 1;
    }, kLong)) << Logs();
  }

  std::string Logs() const {
    return "\n--- car.log\n" + (car_ ? car_->Log() : "") + "\n--- server.log (tail)\n" +
           Tail(server_ ? server_->Log() : "");
  }
  static std::string Tail(const std::string& s) {
    return s.size() > 4000 ? s.substr(s.size() - 4000) : s;
  }

  std::optional<v1::CarInfo> FindCar(const std::string& id) {
    grpc::ClientContext ctx;
    ctx.set_deadline(SystemClock::now() + 5s);
    v1::ListCarsReply reply;
    if (!admin_->ListCars(&ctx, {}, &reply).ok()) return std::nullopt;
    for (const auto& c : reply.cars()) {
      if (c.car_id() == id) return c;
    }
    return std::nullopt;
  }

  std::map<int, v1::VertexInfo> Vertices() {
    grpc::ClientContext ctx;
    ctx.set_deadline(SystemClock::now() + 5s);
    v1::ListVerticesReply reply;
    std::map<int, v1::VertexInfo> out;
    if (!admin_->ListVertices(&ctx, {}, &reply).ok()) return out;
    for (const auto& v : reply.vertices()) out[v.vertex_id()] = v;
    return out;
  }

  std::vector<v1::AuditEvent> Audit() {
    grpc::ClientContext ctx;
    ctx.set_deadline(SystemClock::now() + 5s);
    v1::QueryAuditRequest request;
    request.set_car_id("car-0");
    auto reader = admin_->QueryAudit(&ctx, request);
    std::vector<v1::AuditEvent> out;
    v1::AuditEvent e;
    while (reader->Read(&e)) out.push_back(e);
    EXPECT_TRUE(reader->Finish().ok());
    return out;
  }

  grpc::Status SendCar(int target) {
    grpc::ClientContext ctx;
    ctx.set_deadline(SystemClock::now() + 10s);
    v1::SendCarRequest request;
    request.set_car_id("car-0");
    request.set_target_vertex_id(target);
    request.set_reason("car_process_test");
    v1::SendCarReply reply;
    return admin_->SendCar(&ctx, request, &reply);
  }

  // The car stands on `vertex` with its grant done.
  bool ArrivedAt(int vertex) {
    auto car = FindCar("car-0");
    return car && car->vertex_id() == vertex && car->grant().grant_id() == 0 &&
           car->holds_size() == 1 && car->holds(0) == vertex;
  }

  // The robot did not move over the next `ticks` poses.
  bool StandsStill(int ticks) {
    const auto first = recorder_->Latest();
    const std::size_t start = recorder_->count();
    if (!Eventually([&] { return recorder_->count() >= start + static_cast<std::size_t>(ticks); },
                    kLong)) {
      return false;
    }
    const auto last = recorder_->Latest();
    return first && last && Distance(last->pose, first->pose.x, first->pose.y) < 1e-6;
  }

  std::optional<dss::StatsReport> SimStats() {
    auto client = SimClient::Connect(sim_port_);
    if (!client || !client->Send("stats\n")) return std::nullopt;
    return client->NextStats();
  }

  // The last time the robot was seen within `kRadius` of (x, y), or 0.
  std::int64_t LastSeenInside(double x, double y) const {
    std::int64_t last = 0;
    for (const Sample& s : recorder_->Samples()) {
      if (Distance(s.pose, x, y) <= kRadius) last = s.at_ms;
    }
    return last;
  }

  TempDir dir_;
  std::unique_ptr<ChildProcess> sim_, server_, car_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::Admin::Stub> admin_;
  std::unique_ptr<PoseRecorder> recorder_;
  uint16_t sim_port_ = 0;
};

const v1::AuditEvent* FindEvent(const std::vector<v1::AuditEvent>& log, const std::string& kind,
                                int vertex) {
  for (const auto& e : log) {
    if (e.kind() == kind && e.has_vertex_id() && e.vertex_id() == vertex) return &e;
  }
  return nullptr;
}

class CarDrives : public CarProcessTest, public ::testing::WithParamInterface<std::string> {};

// Drop-off 1 → intersection 6 → parking 5: the car arrives, the server has it
// on 5, the simulator shows it there, and each vertex was released only once
// the robot had left its radius — not when it turned toward the next vertex.
TEST_P(CarDrives, FromDropOffToParkingReleasingEachVertexOnlyAfterLeavingIt) {
  // Real time (dss's 100 ms): the turn inside 6 lasts about 400 ms of wall
  // time, far more than the slack below.
  StartAll(GetParam(), "100");
  ASSERT_TRUE(SendCar(5).ok()) << Logs();
  ASSERT_TRUE(Eventually([&] { return ArrivedAt(5); }, kLong)) << Logs();

  const auto vertices = Vertices();
  EXPECT_EQ(vertices.at(5).state(), v1::VERTEX_OCCUPIED);
  EXPECT_EQ(vertices.at(5).holder(), "car-0");
  EXPECT_EQ(vertices.at(1).state(), v1::VERTEX_FREE);
  EXPECT_EQ(vertices.at(6).state(), v1::VERTEX_FREE);
  ASSERT_TRUE(Eventually([&] {
    auto p = recorder_->Latest();
    return p && Distance(p->pose, 20, 40) <= kRadius;
  }, kLong));

  const auto log = Audit();
  const auto* release1 = FindEvent(log, "release", 1);
  const auto* arrive6 = FindEvent(log, "arrive", 6);
  const auto* release6 = FindEvent(log, "release", 6);
  const auto* arrive5 = FindEvent(log, "arrive", 5);
  ASSERT_TRUE(release1 && arrive6 && release6 && arrive5) << Logs();
  EXPECT_LT(release1->seq(), arrive6->seq());
  EXPECT_LT(arrive6->seq(), release6->seq());
  EXPECT_LT(release6->seq(), arrive5->seq());
  // The robot stays inside 6 for the whole turn toward 5; a car releasing on
  // turning releases ~400 ms before it is last seen inside (checked by
  // making the navigator do so). The slack covers this test reading poses late.
  constexpr std::int64_t kSlackMs = 150;
  EXPECT_GE(release6->at_ms() + kSlackMs, LastSeenInside(40, 40))
      << "vertex 6 was released while the robot was still inside its radius";
  EXPECT_GE(release1->at_ms() + kSlackMs, LastSeenInside(20, 20));
  const auto stats = SimStats();
  ASSERT_TRUE(stats);
  EXPECT_EQ(stats->contacts, 0);
}

INSTANTIATE_TEST_SUITE_P(Laws, CarDrives, ::testing::Values("heading", "paper"));

// The simulator's obstruction robot on the lane 6 → 5: the car stops short
// of it with no contact, the server hears of the obstruction and shows the
// car obstructed; once it is removed the car reports the clearance, drives on
// and arrives.
TEST_F(CarProcessTest, ObstacleAheadStopsTheCarAndItsRemovalLetsItArrive) {
  StartAll("heading");
  auto control = SimClient::Connect(sim_port_);
  ASSERT_TRUE(control);
  ASSERT_TRUE(control->Send("obstacle 24 40\n"));
  ASSERT_TRUE(SendCar(5).ok()) << Logs();

  auto has_exception = [&](const std::string& state) {
    for (const auto& e : Audit()) {
      if (e.kind() == "exception" && e.detail().find("kind=OBSTRUCTION") != std::string::npos &&
          e.detail().find("state=" + state) != std::string::npos) {
        return true;
      }
    }
    return false;
  };
  ASSERT_TRUE(Eventually([&] { return has_exception("start"); }, kLong)) << Logs();
  ASSERT_TRUE(Eventually([&] {
    auto car = FindCar("car-0");
    return car && car->state() == v1::CAR_OBSTRUCTED;
  }, kLong));
  ASSERT_TRUE(StandsStill(10)) << "the wheels should be zero while obstructed";
  const auto stopped = recorder_->Latest();
  ASSERT_TRUE(stopped);
  // Between 6 and the obstacle, short of touching it (centres 7.4 apart at contact).
  EXPECT_GT(Distance(stopped->pose, 24, 40), 7.4);
  EXPECT_LT(stopped->pose.x, 40);
  const auto stats = SimStats();
  ASSERT_TRUE(stats);
  EXPECT_EQ(stats->contacts, 0);

  ASSERT_TRUE(control->Send("obstacle off\n"));
  ASSERT_TRUE(Eventually([&] { return ArrivedAt(5); }, kLong)) << Logs();
  EXPECT_TRUE(has_exception("cleared"));
}

// SIGTERM mid-edge: the car zeroes its wheels before it exits.
TEST_F(CarProcessTest, SigtermMidEdgeStopsTheWheels) {
  StartAll("heading");
  ASSERT_TRUE(SendCar(5).ok()) << Logs();
  ASSERT_TRUE(Eventually([&] {
    auto p = recorder_->Latest();
    return p && Distance(p->pose, 20, 20) > kRadius + 2;
  }, kLong));
  const auto code = car_->Stop(SIGTERM, kLong);
  ASSERT_TRUE(code);
  EXPECT_EQ(*code, 0) << Logs();
  EXPECT_TRUE(StandsStill(10)) << "the robot rolls on after the car exited";
}

}  // namespace
}  // namespace valet::testing
