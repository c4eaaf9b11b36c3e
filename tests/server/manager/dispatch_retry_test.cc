// A dispatch that fails, and the server draining (issue 21): a failed
// dispatch is retried when something it may depend on changes or after a
// doubling backoff, never on every event, and is audited once per cause; a
// draining manager acts on nothing. The clock is the test's: an hour of lot
// time runs in milliseconds.
//
//            4 (parking)   5 (charging)
//                  \       /
//   1 (drop-off) —— 2 (lane) —— 3 (parking)
//                      |
//                  6 (pick-up)
#include <gtest/gtest.h>

#include <future>

#include "server/manager/manager_loop.h"
#include "server/manager/parking_manager.h"
#include "tests/server/manager/fake_fleet.h"

namespace valet::manager_testing {
namespace {

Lot SmallLot() {
  Policy policy;
  policy.battery_low = 0.3;
  policy.battery_charged = 0.9;
  policy.obstruction_timeout_s = 10;
  auto v = [](VertexId id, double x, double y, Role role, std::vector<VertexId> next) {
    return Vertex{id, Point{x, y}, role, std::move(next)};
  };
  auto lot = Lot::Build("small",
                        {v(1, 0, 0, Role::kDropoff, {2}), v(2, 10, 0, Role::kNone, {1, 3, 4, 5, 6}),
                         v(3, 20, 0, Role::kParking, {2}), v(4, 20, 10, Role::kParking, {2}),
                         v(5, 10, 10, Role::kCharging, {2}), v(6, 10, -10, Role::kPickup, {2})},
                        policy);
  EXPECT_TRUE(lot.ok()) << lot.status().ToString();
  return std::move(lot).value();
}

const Status kRefused = Status::Unavailable("valet-server is shutting down");

class DispatchRetryTest : public ::testing::Test {
 protected:
  DispatchRetryTest() : lot_(SmallLot()) {
    ManagerOptions options;
    options.retry_min_ms = 1000;
    options.retry_max_ms = 60000;
    manager_ = std::make_unique<ParkingManager>(lot_, fleet_, [this] { return now_; }, options);
  }

  void Enter(const std::string& car, VertexId vertex, double battery, bool resumed = false) {
    fleet_.Stand(car, vertex);
    manager_->OnEntered(car, 1, vertex, battery, resumed);
  }
  // car-a charges at 5, reaches battery_charged, and its dispatch to parking fails.
  void ChargedCarFails() {
    Enter("car-a", 5, 0.5);
    ASSERT_EQ(manager_->PhaseOf("car-a"), Phase::kCharging);
    fleet_.refuse_dispatch = kRefused;
    manager_->OnBattery("car-a", 0.9);
    ASSERT_EQ(fleet_.dispatch_attempts, 1);
    ASSERT_EQ(fleet_.Count("dispatch_failed"), 1);
    ASSERT_EQ(manager_->PhaseOf("car-a"), Phase::kCharged);
  }
  // Moves the clock to `t`, running the timed checks the loop would run.
  void RunUntil(std::int64_t t) {
    while (true) {
      const auto due = manager_->NextDeadline();
      if (!due || *due > t) break;
      now_ = std::max(now_, *due);
      manager_->Tick();
    }
    now_ = t;
  }
  // An event that makes the manager look at what waits, but frees no spot:
  // another car leaving a lane vertex.
  void Bystander() { manager_->OnDeparted("car-x", 2); }

  std::int64_t now_ = 1000;
  FakeFleet fleet_;
  Lot lot_;
  std::unique_ptr<ParkingManager> manager_;
};

// The busy loop: every later event retried the charged car and wrote
// another dispatch_failed row (555 in 20 s under a drain).
TEST_F(DispatchRetryTest, AFailedDispatchIsNotRetriedOnEveryLaterEvent) {
  ChargedCarFails();
  for (int i = 0; i < 500; ++i) Bystander();
  EXPECT_EQ(fleet_.dispatch_attempts, 1);
  EXPECT_EQ(fleet_.Count("dispatch_failed"), 1);
  EXPECT_NE(fleet_.Last("dispatch_failed")->detail.find("retry_in_ms=1000"), std::string::npos)
      << fleet_.Last("dispatch_failed")->detail;
}

TEST_F(DispatchRetryTest, ItIsRetriedAfterADoublingBackoffAndGoesOnceTheCauseIsGone) {
  ChargedCarFails();
  EXPECT_EQ(manager_->NextDeadline(), now_ + 1000);
  RunUntil(now_ + 999);
  EXPECT_EQ(fleet_.dispatch_attempts, 1);
  RunUntil(now_ + 1);  // the first backoff has passed
  EXPECT_EQ(fleet_.dispatch_attempts, 2);
  EXPECT_EQ(fleet_.Count("dispatch_failed"), 1);  // the same cause: no new row
  EXPECT_EQ(manager_->NextDeadline(), now_ + 2000);
  fleet_.refuse_dispatch = Status::Ok();
  RunUntil(now_ + 2000);
  EXPECT_EQ(fleet_.dispatch_attempts, 3);
  EXPECT_EQ(manager_->PhaseOf("car-a"), Phase::kToParking);
  EXPECT_EQ(fleet_.TargetOf("car-a"), 4);
  EXPECT_EQ(manager_->NextDeadline(), std::nullopt);
}

TEST_F(DispatchRetryTest, ANewCauseIsAuditedOnce) {
  ChargedCarFails();
  fleet_.refuse_dispatch = Status::FailedPrecondition("car-a is not connected");
  RunUntil(now_ + 1000);
  RunUntil(now_ + 2000);
  RunUntil(now_ + 4000);
  EXPECT_EQ(fleet_.dispatch_attempts, 4);
  ASSERT_EQ(fleet_.Count("dispatch_failed"), 2);
  EXPECT_NE(fleet_.Last("dispatch_failed")->detail.find("why=car-a is not connected"),
            std::string::npos);
}

TEST_F(DispatchRetryTest, TheCarReconnectingRetriesAtOnce) {
  ChargedCarFails();
  fleet_.refuse_dispatch = Status::Ok();
  manager_->OnEntered("car-a", 2, 5, 0.9, true);
  EXPECT_EQ(fleet_.dispatch_attempts, 2);
  EXPECT_EQ(manager_->PhaseOf("car-a"), Phase::kToParking);
}

TEST_F(DispatchRetryTest, ASpotFreeingRetriesAtOnce) {
  ChargedCarFails();
  fleet_.refuse_dispatch = Status::Ok();
  manager_->OnDeparted("car-x", 3);  // a parking spot
  EXPECT_EQ(fleet_.dispatch_attempts, 2);
  EXPECT_EQ(manager_->PhaseOf("car-a"), Phase::kToParking);
}

TEST_F(DispatchRetryTest, ABackoffThatEndsWithNothingToTryLeavesNoTimerDue) {
  ChargedCarFails();
  fleet_.Hold(3);
  fleet_.Hold(4);  // no parking spot free: nothing to try when the backoff ends
  RunUntil(now_ + 1000);
  EXPECT_EQ(fleet_.dispatch_attempts, 1);
  EXPECT_EQ(manager_->NextDeadline(), std::nullopt);  // the loop sleeps until an event
}

TEST_F(DispatchRetryTest, ACarWaitingAtDropOffWhoseDispatchFailsKeepsWaiting) {
  fleet_.Hold(3);
  fleet_.Hold(4);
  fleet_.Hold(5);
  Enter("car-b", 1, 0.8);
  ASSERT_TRUE(manager_->DropOff("car-b").ok());
  ASSERT_EQ(manager_->PhaseOf("car-b"), Phase::kAwaitingSpace);
  fleet_.refuse_dispatch = kRefused;
  fleet_.Free(3);
  manager_->OnDeparted("car-x", 3);
  EXPECT_EQ(fleet_.dispatch_attempts, 1);
  EXPECT_EQ(manager_->PhaseOf("car-b"), Phase::kAwaitingSpace);  // not forgotten
  fleet_.refuse_dispatch = Status::Ok();
  RunUntil(now_ + 1000);
  EXPECT_EQ(manager_->PhaseOf("car-b"), Phase::kToParking);
  EXPECT_EQ(fleet_.TargetOf("car-b"), 3);
}

// The acceptance test: one car that cannot be dispatched for an hour
// of lot time, with an event every second, writes a bounded number of rows.
TEST_F(DispatchRetryTest, AnHourOfACarThatCanNeverBeDispatchedWritesOneRow) {
  ChargedCarFails();
  const std::int64_t start = now_;
  for (std::int64_t t = start + 1000; t <= start + 3600 * 1000; t += 1000) {
    RunUntil(t);
    Bystander();
  }
  EXPECT_EQ(fleet_.Count("dispatch_failed"), 1);
  // 1+2+4+…+32 s, then every 60 s: about 65 attempts in the hour, not 3,600.
  EXPECT_GE(fleet_.dispatch_attempts, 55);
  EXPECT_LE(fleet_.dispatch_attempts, 70);
  EXPECT_EQ(fleet_.audit.size(), 2u + 1u);  // charge_start, charged, dispatch_failed
}

TEST_F(DispatchRetryTest, AnHourWithEverySpotBlockedWritesOneWaitRowAndTriesNothing) {
  fleet_.Hold(3);
  fleet_.Hold(4);
  fleet_.Hold(5);
  fleet_.Hold(6);
  Enter("car-b", 1, 0.8);
  ASSERT_TRUE(manager_->DropOff("car-b").ok());
  Enter("car-c", 5, 0.95);  // charged at once; parking full: it rests, ready
  ASSERT_TRUE(manager_->RequestPickup(std::string("car-c")).ok());  // pick-up 6 busy: queued
  const std::size_t rows = fleet_.audit.size();
  const std::int64_t start = now_;
  for (std::int64_t t = start + 1000; t <= start + 3600 * 1000; t += 1000) {
    RunUntil(t);
    Bystander();
  }
  EXPECT_EQ(fleet_.dispatch_attempts, 0);
  EXPECT_EQ(fleet_.audit.size(), rows);
  EXPECT_EQ(fleet_.Count("dropoff_wait"), 1);
  EXPECT_EQ(fleet_.Count("pickup_queued"), 1);
}

// ---- Draining

TEST_F(DispatchRetryTest, ADrainingManagerActsOnNothingAndRefusesRequests) {
  Enter("car-a", 5, 0.5);
  Enter("car-b", 1, 0.8);
  manager_->OnObstruction("car-b", 1, false);
  const std::size_t rows = fleet_.audit.size();
  const std::size_t told = fleet_.told.size();
  manager_->BeginDrain();
  EXPECT_TRUE(manager_->draining());
  EXPECT_EQ(manager_->NextDeadline(), std::nullopt);  // the obstruction timeout no longer runs
  manager_->OnBattery("car-a", 0.95);  // battery_charged during the drain
  manager_->OnDeparted("car-x", 3);
  manager_->OnArrived("car-b", 1);
  manager_->OnEntered("car-c", 2, 6, 0.8, false);
  now_ += 3600 * 1000;
  manager_->Tick();
  EXPECT_EQ(fleet_.dispatch_attempts, 0);
  EXPECT_EQ(fleet_.audit.size(), rows);
  EXPECT_EQ(fleet_.told.size(), told);
  EXPECT_EQ(fleet_.stop_new_grants, 0);
  EXPECT_EQ(manager_->DropOff("car-b").status().code(), Code::kUnavailable);
  EXPECT_EQ(manager_->RequestPickup(std::nullopt).status().code(), Code::kUnavailable);
  EXPECT_EQ(manager_->Shutdown("operator").status().code(), Code::kUnavailable);
}

std::int64_t Frozen() { return 1000; }

// The drain overtakes what is queued: the reports still waiting for the
// manager (a car reaching battery_charged among them) are handled without
// acting on any, and a request waiting behind them is answered UNAVAILABLE.
TEST(ManagerLoopDrain, BeginDrainOvertakesTheQueue) {
  const Lot lot = SmallLot();
  FakeFleet fleet;
  fleet.Stand("car-a", 5);
  std::promise<void> busy;
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  Result<PickupOutcome> pickup = Status::Internal("not answered");
  {
    ManagerLoop loop(Frozen);
    loop.Start(std::make_unique<ParkingManager>(lot, fleet, Frozen));
    loop.Post([](ParkingManager& m) { m.OnEntered("car-a", 1, 5, 0.5, false); });
    loop.Post([&busy, released](ParkingManager&) {  // the manager is busy
      busy.set_value();
      released.wait();
    });
    for (int i = 0; i < 200; ++i) {
      loop.Post([](ParkingManager& m) { m.OnBattery("car-a", 0.95); });
    }
    auto answer = std::async(std::launch::async, [&] {
      return loop.Call<Result<PickupOutcome>>(
          [](ParkingManager& m) { return m.RequestPickup(std::nullopt); });
    });
    busy.get_future().wait();
    loop.BeginDrain();
    release.set_value();
    pickup = answer.get();
  }
  EXPECT_EQ(pickup.status().code(), Code::kUnavailable);
  EXPECT_EQ(fleet.dispatch_attempts, 0);
  EXPECT_EQ(fleet.Count("charged"), 0);
}

}  // namespace
}  // namespace valet::manager_testing
