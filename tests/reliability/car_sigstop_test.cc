// A real valet-car process frozen with SIGSTOP past the heartbeat (issue 9):
// the server marks it lost on its silence, keeps every vertex it may
// physically occupy blocked for it (quarantined — nothing is handed over),
// fences its old session (ABORTED), and after SIGCONT the same process
// resyncs under a new epoch and carries on; the car waiting behind it gets
// its path only once the frozen car has physically left.
//
// Real processes throughout (valet-sim, valet-server, two valet-car) through
// the e2e LotHarness, whose TearDown checks the physics (no contact, robots
// never closer than two radii) and replays the audit log. Every wait is on
// an event with a generous deadline. The stop lands wherever the car is when
// the test sees it mid-edge; the assertions hold for any such moment.
#include <signal.h>
#include <sys/types.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>

#include "tests/e2e/lot_harness.h"
#include "tests/server/rpc/car_client.h"
#include "valet/v1/admin.grpc.pb.h"

namespace valet::testing {
namespace {

using namespace std::chrono_literals;
using SystemClock = std::chrono::system_clock;

constexpr double kRadius = 4.0;  // seed-16's vertex_radius
// The car reports a vertex left a quarter-radius beyond its radius
// (client/navigator.h kReleaseMarginFraction): within this it may still hold it.
constexpr double kMayOccupy = kRadius * 1.25;

// The kernel's word on whether `pid` is stopped: state T in /proc/PID/stat.
bool KernelSaysStopped(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto close = stat.rfind(')');  // the command name may hold spaces
  return close != std::string::npos && close + 2 < stat.size() &&
         (stat[close + 2] == 'T' || stat[close + 2] == 't');
}

// SIGSTOPs a child and always lets it go again, even when an assertion ends
// the test early: a frozen child would ignore TearDown's SIGTERM.
class Frozen {
 public:
  explicit Frozen(pid_t pid) : pid_(pid) {
    if (kill(pid_, SIGSTOP) == 0) {
      stopped_ = Eventually([&] { return KernelSaysStopped(pid_); }, kLong);
    }
  }
  ~Frozen() { Thaw(); }
  Frozen(const Frozen&) = delete;
  Frozen& operator=(const Frozen&) = delete;

  bool stopped() const { return stopped_; }
  void Thaw() {
    if (pid_ > 0) kill(pid_, SIGCONT);
    pid_ = -1;
  }

 private:
  pid_t pid_;
  bool stopped_ = false;
};

// For the report: how long the server and the car took, on this machine.
void Measured(const char* what, std::chrono::steady_clock::time_point since) {
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(
      std::chrono::steady_clock::now() - since).count();
  std::cout << "[ measured ] " << what << ": " << ms << " ms\n";
  ::testing::Test::RecordProperty(what, static_cast<int>(ms));
}

std::set<int> Holds(const v1::CarInfo& car) { return {car.holds().begin(), car.holds().end()}; }

std::string Join(const std::set<int>& s) {
  std::string out;
  for (int v : s) out += (out.empty() ? "" : ",") + std::to_string(v);
  return out;
}

bool PathHas(const v1::AuditEvent& e, int vertex) {
  for (int v : e.path()) {
    if (v == vertex) return true;
  }
  return false;
}

class CarSigstopTest : public LotHarness {
 protected:
  void Connect() {
    channel_ = grpc::CreateChannel(server_address(), grpc::InsecureChannelCredentials());
    admin_ = v1::Admin::NewStub(channel_);
  }

  std::map<int, v1::VertexInfo> Vertices() {
    grpc::ClientContext ctx;
    ctx.set_deadline(SystemClock::now() + 10s);
    v1::ListVerticesReply reply;
    std::map<int, v1::VertexInfo> out;
    if (!admin_->ListVertices(&ctx, {}, &reply).ok()) return out;
    for (const auto& v : reply.vertices()) out[v.vertex_id()] = v;
    return out;
  }

  v1::VerifyAuditReply Verify() {
    grpc::ClientContext ctx;
    ctx.set_deadline(SystemClock::now() + 30s);
    v1::VerifyAuditReply reply;
    const grpc::Status s = admin_->VerifyAudit(&ctx, {}, &reply);
    EXPECT_TRUE(s.ok()) << s.error_message();
    return reply;
  }

  // Every vertex whose centre lies within `range` of the robot's position.
  static std::set<int> VerticesNear(const dss::RobotPose& p, double range) {
    std::set<int> out;
    for (int v = 1; v <= 16; ++v) {
      const auto [x, y, unused] = OnVertex(v);
      if (std::hypot(p.x - x, p.y - y) <= range) out.insert(v);
    }
    return out;
  }

  std::optional<dss::RobotPose> PoseOf(int robot) {
    auto poses = LatestPoses();
    if (!poses) return std::nullopt;
    const dss::RobotPose* p = poses->Find(robot);
    if (p == nullptr) return std::nullopt;
    return *p;
  }

  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::Admin::Stub> admin_;
};

// car-a drives 9 → 10 → 11 → 16 and is frozen on its first edge, so 11 is
// always still ahead of it; car-b stands on 12 and wants 15, reached only
// through 11.
TEST_F(CarSigstopTest, FrozenPastHeartbeatKeepsItsHoldsIsFencedAndResyncsAfterSigcont) {
  // 2x real time leaves the test a whole edge (about a second) to freeze
  // car-a before 11; the robot's motor watchdog stops a robot whose car
  // went silent, as a real one would.
  StartLot({OnVertex(9, 0), OnVertex(12, M_PI)}, {.tick_ms = "50", .watchdog_ms = "200"});
  StartCar(0, {"car-a"});
  StartCar(1, {"car-b"});
  Connect();

  v1::SendCarReply sent;
  ASSERT_TRUE(SendCar("car-a", 16, &sent).ok()) << Logs();
  ASSERT_TRUE(sent.has_grant()) << "car-a not granted at once\n" << Logs();
  const std::vector<int> path(sent.grant().path().begin(), sent.grant().path().end());
  ASSERT_EQ(path, (std::vector<int>{9, 10, 11, 16})) << Logs();

  // Mid-edge: out of 9's radius, driving its grant.
  std::optional<dss::RobotPose> moving;
  ASSERT_TRUE(Eventually([&] {
    moving = PoseOf(0);
    const auto [x9, y9, unused] = OnVertex(9);
    return moving && std::hypot(moving->x - x9, moving->y - y9) > kRadius;
  }, kLong)) << "car-a never left 9\n" << Logs();
  const auto before = FindCar("car-a");
  ASSERT_TRUE(before);
  ASSERT_EQ(before->state(), v1::CAR_DRIVING) << Logs();

  const auto stopped_at = std::chrono::steady_clock::now();
  Frozen frozen(CarProcess("car-a")->pid());
  ASSERT_TRUE(frozen.stopped()) << "car-a did not stop on SIGSTOP";
  const std::string old_session = before->session_id();
  const std::int64_t old_epoch = before->epoch();
  ASSERT_FALSE(old_session.empty());

  // Lost on its silence: the heartbeat watchdog quarantines it.
  const auto quarantine = events().WaitAudit("quarantine", "car-a");
  ASSERT_TRUE(quarantine) << "car-a never marked lost\n" << Logs();
  Measured("SIGSTOP to quarantine", stopped_at);
  ASSERT_TRUE(CarEventually("car-a", [](const v1::CarInfo& c) { return c.state() == v1::CAR_LOST; }))
      << Logs();
  EXPECT_NE(quarantine->detail().find("heartbeat_timeout_s"), std::string::npos)
      << quarantine->detail();

  // The robot came to rest where the stop left it (motor watchdog).
  ASSERT_TRUE(RobotAtRest(0)) << Logs();
  const auto rest = PoseOf(0);
  ASSERT_TRUE(rest);

  // The server's rule (rules.cc Quarantine): a lost car may still be driving
  // its grant, so it keeps every hold — where it stands and what lies ahead —
  // turned quarantined; only its waiting requests go. Nothing is handed over.
  const auto lost = FindCar("car-a");
  ASSERT_TRUE(lost);
  const std::set<int> quarantined = Holds(*lost);
  EXPECT_TRUE(quarantined.count(11) && quarantined.count(16))
      << "the grant's vertices ahead were released: " << Join(quarantined) << Logs();
  for (int v : quarantined) {
    EXPECT_TRUE(v == 9 || v == 10 || v == 11 || v == 16) << "car-a holds " << v << " off its grant";
  }
  const auto vertices = Vertices();
  for (const auto& [id, v] : vertices) {
    if (v.holder() == "car-a") {
      EXPECT_EQ(v.state(), v1::VERTEX_QUARANTINED) << "vertex " << id;
      EXPECT_TRUE(quarantined.count(id)) << "vertex " << id;
    } else {
      EXPECT_FALSE(quarantined.count(id)) << "ListCars and ListVertices disagree on " << id;
    }
  }
  // Occupancy is physical: whatever the robot may stand in stays its own.
  for (int v : VerticesNear(*rest, kMayOccupy)) {
    EXPECT_TRUE(quarantined.count(v)) << "robot at (" << rest->x << ", " << rest->y
                                      << ") may occupy " << v << " but car-a holds only "
                                      << Join(quarantined) << Logs();
  }

  // Fenced: the frozen car's session is refused, and refusing touches nothing.
  CarClient probe(channel_, "car-a");
  const grpc::Status stale = probe.Release(11, old_session, old_epoch);
  EXPECT_EQ(stale.error_code(), grpc::StatusCode::ABORTED) << stale.error_message();
  EXPECT_EQ(Vertices()[11].holder(), "car-a");

  // car-b wants 15 through 11: it must wait for the frozen car, not get 11.
  v1::SendCarReply b_sent;
  ASSERT_TRUE(SendCar("car-b", 15, &b_sent).ok()) << Logs();
  EXPECT_TRUE(b_sent.waiting()) << "car-b granted through a lost car's vertices\n" << Logs();
  bool waits_for_a = false;
  for (const auto& c : b_sent.waiting_for()) {
    if (c.vertex_id() == 11 && c.holder() == "car-a" && c.hold_kind() == "quarantined") {
      waits_for_a = true;
    }
  }
  EXPECT_TRUE(waits_for_a) << b_sent.DebugString();
  // A heartbeat period more of silence changes nothing: no grant to car-b, no
  // release of car-a's. (Bounded look; the order check below is the proof.)
  const auto early = events().WaitAudit([&](const v1::AuditEvent& e) {
    return e.seq() > quarantine->seq() &&
           ((e.kind() == "grant" && e.car_id() == "car-b") ||
            (e.kind() == "release" && e.car_id() == "car-a"));
  }, 1500ms);
  EXPECT_FALSE(early) << "while car-a is frozen: " << early->kind() << " " << early->car_id()
                      << Logs();
  EXPECT_EQ(FindCar("car-b")->state(), v1::CAR_WAITING) << Logs();
  EXPECT_EQ(Holds(*FindCar("car-a")), quarantined) << Logs();
  const auto still = PoseOf(0);
  ASSERT_TRUE(still);
  EXPECT_NEAR(still->x, rest->x, 1e-6) << "car-a's robot moved while its car was frozen";
  EXPECT_NEAR(still->y, rest->y, 1e-6) << "car-a's robot moved while its car was frozen";

  // SIGCONT: the same process notices its stream is gone, finishes its edge,
  // says hello again and is resynced under a new epoch.
  const auto thawed_at = std::chrono::steady_clock::now();
  frozen.Thaw();
  const auto resync = events().WaitAudit("resync", "car-a");
  ASSERT_TRUE(resync) << "car-a never resynced after SIGCONT\n" << Logs()
                      << CarProcess("car-a")->Log();
  Measured("SIGCONT to resync", thawed_at);
  ASSERT_TRUE(CarEventually("car-a", [&](const v1::CarInfo& c) {
    return c.state() != v1::CAR_LOST && !c.session_id().empty() && c.epoch() > old_epoch;
  })) << Logs();
  // The resync kept where it stands and what lies ahead; what it left behind is free.
  const auto from = std::find(path.begin(), path.end(), resync->vertex_id());
  ASSERT_NE(from, path.end()) << "resynced off its grant at " << resync->vertex_id();
  const std::set<int> ahead(from, path.end());
  for (int v : Holds(*FindCar("car-a"))) {
    EXPECT_TRUE(ahead.count(v)) << "car-a still holds " << v << " behind it after the resync";
  }
  // The old epoch stays fenced after the resync.
  const grpc::Status after = probe.Release(11, old_session, old_epoch);
  EXPECT_EQ(after.error_code(), grpc::StatusCode::ABORTED) << after.error_message();

  // It carries on to its target; car-b then gets 11 and goes to 15.
  EXPECT_TRUE(RestsAt("car-a", 16)) << Logs() << CarProcess("car-a")->Log();
  EXPECT_TRUE(RestsAt("car-b", 15)) << Logs();

  // Order in the audit log: while lost, nothing of car-a's was released; car-b
  // entered 11 only after car-a resynced and reported leaving it (whole-path,
  // its grant through 11 came only then; pipelined, it may have been granted
  // behind car-a before, rules.h F1).
  std::int64_t a_left_11 = 0, b_grant_11 = 0, b_entered_11 = 0;
  for (const auto& e : events().Audit()) {
    // The resync itself releases what the car has left behind (audited
    // "reason=resync", just before its resync row); nothing else may.
    if (e.kind() == "release" && e.car_id() == "car-a" && e.seq() > quarantine->seq() &&
        e.seq() < resync->seq() && e.detail() != "reason=resync") {
      ADD_FAILURE() << "car-a's vertex " << e.vertex_id() << " released while it was lost";
    }
    if (e.kind() == "release" && e.car_id() == "car-a" && e.vertex_id() == 11 && a_left_11 == 0) {
      a_left_11 = e.seq();
    }
    if (e.kind() == "grant" && e.car_id() == "car-b" && PathHas(e, 11) && b_grant_11 == 0) {
      b_grant_11 = e.seq();
    }
    if (e.kind() == "arrive" && e.car_id() == "car-b" && e.vertex_id() == 11 && b_entered_11 == 0) {
      b_entered_11 = e.seq();
    }
  }
  EXPECT_GT(a_left_11, resync->seq()) << events().Describe();
  EXPECT_GT(b_entered_11, a_left_11) << events().Describe();
  if (!Pipelined()) {
    EXPECT_GT(b_grant_11, a_left_11) << events().Describe();
  }

  // What operators saw of it: lost on its silence, then the same process
  // back under a new session and epoch, resumed where it stood — alive, so
  // whatever its old session was refused did not bring it down.
  bool lost_event = false, back = false;
  const std::string back_detail =
      "epoch=" + std::to_string(FindCar("car-a")->epoch()) +
      " vertex=" + std::to_string(resync->vertex_id()) + " resumed=1";
  for (const auto& e : events().Events()) {
    if (!e.has_car() || e.car().car_id() != "car-a") continue;
    if (e.car().what() == "lost") {
      EXPECT_EQ(e.car().detail(), "reason=heartbeat_missed");
      lost_event = true;
    }
    if (lost_event && e.car().what() == "connected" &&
        e.car().detail().find(back_detail) != std::string::npos) {
      EXPECT_EQ(e.car().detail().find("session=" + old_session), std::string::npos);
      back = true;
    }
  }
  EXPECT_TRUE(lost_event && back) << back_detail << Logs();
  EXPECT_TRUE(CarProcess("car-a")->Alive());

  const v1::VerifyAuditReply verdict = Verify();
  EXPECT_TRUE(verdict.ok()) << verdict.DebugString();
}

// The same with car-a standing on 9 with no grant when it is frozen: 9 stays
// its own (quarantined), car-b's request for 9 waits, and after SIGCONT the
// car resyncs on 9 under a new epoch — still holding it, since it stands
// there — and car-b gets 9 only once car-a has been sent away and left.
TEST_F(CarSigstopTest, FrozenWhileStandingKeepsItsVertexAndResyncsOnIt) {
  StartLot({OnVertex(9, 0), OnVertex(12, M_PI)}, {.tick_ms = "50", .watchdog_ms = "200"});
  StartCar(0, {"car-a"});
  StartCar(1, {"car-b"});
  Connect();
  ASSERT_TRUE(RestsAt("car-a", 9)) << Logs();
  const auto before = FindCar("car-a");
  ASSERT_TRUE(before);
  const auto start = PoseOf(0);
  ASSERT_TRUE(start);

  Frozen frozen(CarProcess("car-a")->pid());
  ASSERT_TRUE(frozen.stopped()) << "car-a did not stop on SIGSTOP";
  const auto quarantine = events().WaitAudit("quarantine", "car-a");
  ASSERT_TRUE(quarantine) << "car-a never marked lost\n" << Logs();
  ASSERT_TRUE(CarEventually("car-a", [](const v1::CarInfo& c) { return c.state() == v1::CAR_LOST; }))
      << Logs();
  EXPECT_EQ(Holds(*FindCar("car-a")), std::set<int>{9}) << Logs();
  auto vertices = Vertices();
  EXPECT_EQ(vertices[9].holder(), "car-a");
  EXPECT_EQ(vertices[9].state(), v1::VERTEX_QUARANTINED);

  CarClient probe(channel_, "car-a");
  const grpc::Status stale = probe.Release(9, before->session_id(), before->epoch());
  EXPECT_EQ(stale.error_code(), grpc::StatusCode::ABORTED) << stale.error_message();

  v1::SendCarReply b_sent;
  ASSERT_TRUE(SendCar("car-b", 9, &b_sent).ok()) << Logs();
  EXPECT_TRUE(b_sent.waiting()) << "car-b granted a lost car's vertex\n" << Logs();
  ASSERT_TRUE(CarEventually("car-b", [](const v1::CarInfo& c) { return c.state() == v1::CAR_WAITING; }))
      << Logs();
  const auto still = PoseOf(0);
  ASSERT_TRUE(still);
  EXPECT_LT(std::hypot(still->x - start->x, still->y - start->y), 1e-6)
      << "car-a's robot moved while its car was frozen";

  frozen.Thaw();
  const auto resync = events().WaitAudit("resync", "car-a");
  ASSERT_TRUE(resync) << "car-a never resynced after SIGCONT\n" << Logs()
                      << CarProcess("car-a")->Log();
  EXPECT_EQ(resync->vertex_id(), 9);
  ASSERT_TRUE(CarEventually("car-a", [&](const v1::CarInfo& c) {
    return c.state() != v1::CAR_LOST && !c.session_id().empty() && c.epoch() > before->epoch();
  })) << Logs();
  vertices = Vertices();
  EXPECT_EQ(vertices[9].holder(), "car-a");
  EXPECT_EQ(vertices[9].state(), v1::VERTEX_OCCUPIED);
  EXPECT_EQ(probe.Release(9, before->session_id(), before->epoch()).error_code(),
            grpc::StatusCode::ABORTED);

  // car-b's request for 9 is now stalled behind car-a, parked there with no
  // plan: the parking manager moves car-a aside (make_room, rules.h R5),
  // and car-b follows once 9 is free.
  const auto aside = events().WaitAudit("make_room", "car-a");
  ASSERT_TRUE(aside) << Logs();
  EXPECT_TRUE(RestsAt("car-a", static_cast<int>(aside->vertex_id())))
      << Logs() << CarProcess("car-a")->Log();
  EXPECT_TRUE(RestsAt("car-b", 9)) << Logs();
  // The event stream can trail what ListCars shows (a CI run read it one
  // row short): wait for car-b's arrival row itself before reading the log.
  ASSERT_TRUE(events().WaitAudit([](const v1::AuditEvent& e) {
    return e.kind() == "arrive" && e.car_id() == "car-b" && e.vertex_id() == 9;
  })) << events().Describe();
  // car-b enters 9 only after car-a left it (pipelined, it may be granted
  // behind car-a before that).
  std::int64_t a_left_9 = 0, b_grant = 0, b_entered_9 = 0;
  for (const auto& e : events().Audit()) {
    if (e.kind() == "release" && e.car_id() == "car-a" && e.vertex_id() == 9 && a_left_9 == 0) {
      a_left_9 = e.seq();
    }
    if (e.kind() == "grant" && e.car_id() == "car-b" && b_grant == 0) b_grant = e.seq();
    if (e.kind() == "arrive" && e.car_id() == "car-b" && e.vertex_id() == 9 && b_entered_9 == 0) {
      b_entered_9 = e.seq();
    }
  }
  EXPECT_GT(a_left_9, resync->seq()) << events().Describe();
  EXPECT_GT(b_entered_9, a_left_9) << events().Describe();
  if (!Pipelined()) {
    EXPECT_GT(b_grant, a_left_9) << events().Describe();
  }
  EXPECT_TRUE(CarProcess("car-a")->Alive());
  EXPECT_TRUE(Verify().ok());
}

}  // namespace
}  // namespace valet::testing
