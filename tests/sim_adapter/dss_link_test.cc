// DssLink against a real valet-sim process.
#include "sim_adapter/dss_link.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <fstream>
#include <mutex>
#include <string>

#include "tests/sim_adapter/sim_process.h"

namespace valet::dss {
namespace {

using std::chrono::milliseconds;
using testing::Eventually;
using testing::kDeadline;
using testing::SimProcess;

// A clock that moves only when told to, from any thread.
class FakeClock final : public Clock {
 public:
  time_point Now() const override { return time_point(std::chrono::nanoseconds(ns_.load())); }
  void Advance(milliseconds d) {
    ns_ += std::chrono::duration_cast<std::chrono::nanoseconds>(d).count();
  }

 private:
  std::atomic<int64_t> ns_{1'000'000'000};
};

DssLinkOptions OptionsFor(uint16_t port, int robot) {
  DssLinkOptions o;
  o.sim = {"127.0.0.1", port};
  o.robot_id = robot;
  o.initial_backoff = milliseconds(10);
  o.max_backoff = milliseconds(100);
  return o;
}

std::unique_ptr<DssLink> StartLink(DssLinkOptions options, const Clock* clock = nullptr) {
  auto link = DssLink::Start(std::move(options), clock);
  EXPECT_TRUE(link.ok()) << link.status().ToString();
  return link.ok() ? std::move(link).value() : nullptr;
}

TEST(DssLink, PosesArriveForEveryRobot) {
  auto sim = SimProcess::Start({"--robots", "3", "--tick-ms", "5"});
  ASSERT_TRUE(sim);
  auto link = StartLink(OptionsFor(sim->port(), 1));
  ASSERT_TRUE(link);
  auto first = link->WaitForPoses(0, kDeadline);
  ASSERT_TRUE(first);
  EXPECT_GE(first->sequence, 1u);
  EXPECT_EQ(first->poses.robots.size(), 3u);
  auto next = link->WaitForPoses(first->sequence, kDeadline);
  ASSERT_TRUE(next);
  EXPECT_GT(next->sequence, first->sequence);
  ASSERT_TRUE(link->OwnPose());
  EXPECT_EQ(link->OwnPose()->id, 1);
  EXPECT_FALSE(link->IsStale());
  EXPECT_TRUE(link->IsConnected());
  EXPECT_EQ(link->counters().malformed_messages, 0u);
}

TEST(DssLink, CommandsMoveTheOwnRobot) {
  const std::string spawn = ::testing::TempDir() + "link.spawn";
  std::ofstream(spawn) << "20 30 0\n20 70 0\n";  // far apart: robot 0 cannot push robot 1
  auto sim = SimProcess::Start({"--spawn-file", spawn, "--tick-ms", "5"});
  ASSERT_TRUE(sim);
  auto link = StartLink(OptionsFor(sim->port(), 0));
  ASSERT_TRUE(link);
  auto start = link->WaitForPoses(0, kDeadline);
  ASSERT_TRUE(start);
  const double x0 = start->poses.Find(0)->x;
  const double other_x0 = start->poses.Find(1)->x;
  ASSERT_TRUE(link->SendWheels(10, 10, {true, false, false}).ok());
  uint64_t seq = start->sequence;
  bool moved = false;
  while (!moved) {
    auto s = link->WaitForPoses(seq, kDeadline);
    ASSERT_TRUE(s) << "robot 0 never moved";
    seq = s->sequence;
    moved = s->poses.Find(0)->x > x0 + 2;
    EXPECT_EQ(s->poses.Find(1)->x, other_x0);
  }
}

TEST(DssLink, RefusesToCommandAnotherRobot) {
  auto sim = SimProcess::Start({"--robots", "2", "--tick-ms", "5"});
  ASSERT_TRUE(sim);
  auto link = StartLink(OptionsFor(sim->port(), 0));
  ASSERT_TRUE(link);
  ASSERT_TRUE(link->WaitForPoses(0, kDeadline));
  Status s = link->Send({1, 10, 10, {}});
  EXPECT_EQ(s.code(), Code::kPermissionDenied);
  EXPECT_EQ(s.message(), "DssLink::Send: this link drives robot 0, refusing a command for robot 1");
}

TEST(DssLink, SendWhileDisconnectedIsUnavailableAndNotQueued) {
  // Find a port nobody listens on: start a sim, note its port, stop it.
  auto sim = SimProcess::Start({"--robots", "1", "--tick-ms", "5"});
  ASSERT_TRUE(sim);
  const uint16_t port = sim->port();
  ASSERT_EQ(sim->Terminate(), 0);
  auto link = StartLink(OptionsFor(port, 0));
  ASSERT_TRUE(link);
  EXPECT_EQ(link->SendWheels(20, 20).code(), Code::kUnavailable);
  ASSERT_TRUE(Eventually([&] { return !link->counters().last_error.empty(); }));
  EXPECT_NE(link->counters().last_error.find("Connection refused"), std::string::npos)
      << link->counters().last_error;

  // The simulator comes up on that port: the link connects by itself, and
  // the command refused earlier has not been kept to move the robot now.
  auto again = SimProcess::Start({"--robots", "1", "--tick-ms", "5", "--listen",
                                  "127.0.0.1:" + std::to_string(port)});
  ASSERT_TRUE(again);
  auto first = link->WaitForPoses(0, kDeadline);
  ASSERT_TRUE(first);
  auto later = link->WaitForPoses(first->sequence + 20, kDeadline);
  ASSERT_TRUE(later);
  EXPECT_EQ(later->poses.Find(0)->x, first->poses.Find(0)->x);
}

TEST(DssLink, ReconnectsAfterTheSimulatorRestarts) {
  auto sim = SimProcess::Start({"--robots", "1", "--tick-ms", "5"});
  ASSERT_TRUE(sim);
  const uint16_t port = sim->port();
  auto link = StartLink(OptionsFor(port, 0));
  ASSERT_TRUE(link);
  auto before = link->WaitForPoses(0, kDeadline);
  ASSERT_TRUE(before);
  ASSERT_EQ(sim->Terminate(), 0);
  ASSERT_TRUE(Eventually([&] { return !link->IsConnected(); }));

  auto restarted = SimProcess::Start({"--robots", "1", "--tick-ms", "5", "--listen",
                                      "127.0.0.1:" + std::to_string(port)});
  ASSERT_TRUE(restarted);
  auto after = link->WaitForPoses(link->Snapshot().sequence, kDeadline);
  ASSERT_TRUE(after) << "no poses after the restart; last error: "
                     << link->counters().last_error;
  EXPECT_TRUE(link->IsConnected());
  // At least one reconnect. Not exactly one: while the old simulator exits,
  // the kernel may still complete a connection on its listening socket that
  // is then closed unread, and the link rightly connects again.
  EXPECT_GE(link->counters().connects, 2u);
  EXPECT_TRUE(link->SendWheels(5, 5).ok());
}

TEST(DssLink, StaleWhenNoPoseForLongerThanTheSetting) {
  auto sim = SimProcess::Start({"--robots", "1", "--tick-ms", "5"});
  ASSERT_TRUE(sim);
  FakeClock clock;
  DssLinkOptions options = OptionsFor(sim->port(), 0);
  options.stale_after = milliseconds(300);
  auto link = StartLink(options, &clock);
  ASSERT_TRUE(link);
  EXPECT_TRUE(link->IsStale()) << "no pose yet";
  auto got = link->WaitForPoses(0, kDeadline);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->received_at, clock.Now()) << "stamped with the injected clock";
  EXPECT_FALSE(link->IsStale());
  // Stop the poses, then let the injected time pass.
  ASSERT_EQ(sim->Terminate(), 0);
  ASSERT_TRUE(Eventually([&] { return !link->IsConnected(); }));
  clock.Advance(milliseconds(299));
  EXPECT_FALSE(link->IsStale());
  clock.Advance(milliseconds(2));
  EXPECT_TRUE(link->IsStale());
  ASSERT_TRUE(link->OwnPose()) << "the last pose is still available, just stale";
}

TEST(DssLink, StaleWhenTheOwnRobotIsNeverListed) {
  auto sim = SimProcess::Start({"--robots", "2", "--tick-ms", "5"});
  ASSERT_TRUE(sim);
  auto link = StartLink(OptionsFor(sim->port(), 5));
  ASSERT_TRUE(link);
  auto s = link->WaitForPoses(0, kDeadline);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->poses.robots.size(), 2u);
  EXPECT_TRUE(link->IsStale());
  EXPECT_FALSE(link->OwnPose());
}

TEST(DssLink, CallbackRunsForEachPosesMessage) {
  auto sim = SimProcess::Start({"--robots", "1", "--tick-ms", "5"});
  ASSERT_TRUE(sim);
  std::mutex mu;
  std::condition_variable cv;
  std::vector<uint64_t> sequences;
  DssLinkOptions options = OptionsFor(sim->port(), 0);
  options.on_poses = [&](const PoseSnapshot& s) {
    std::lock_guard lock(mu);
    sequences.push_back(s.sequence);
    cv.notify_all();
  };
  auto link = StartLink(options);
  ASSERT_TRUE(link);
  std::unique_lock lock(mu);
  ASSERT_TRUE(cv.wait_for(lock, kDeadline, [&] { return sequences.size() >= 5; }));
  for (size_t i = 0; i < sequences.size(); ++i) EXPECT_EQ(sequences[i], i + 1);
}

TEST(DssLink, WaitForPosesTimesOutWithoutASimulator) {
  auto link = StartLink(OptionsFor(1, 0));  // port 1: nothing listens there
  ASSERT_TRUE(link);
  EXPECT_FALSE(link->WaitForPoses(0, milliseconds(50)));
  EXPECT_FALSE(link->IsConnected());
}

TEST(DssLink, RejectsBadOptions) {
  DssLinkOptions o;
  o.robot_id = -1;
  EXPECT_EQ(DssLink::Start(o).status().code(), Code::kInvalidArgument);
  o.robot_id = 0;
  o.max_backoff = milliseconds(1);
  EXPECT_EQ(DssLink::Start(o).status().code(), Code::kInvalidArgument);
}

}  // namespace
}  // namespace valet::dss
