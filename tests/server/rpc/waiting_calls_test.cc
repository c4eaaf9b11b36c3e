// WaitingCalls' contract: a waiting ReservePath is ended exactly once — by
// its grant, or by its deadline, its cancellation or the server no longer
// accepting work — and a grant that loses the race to a give-up stays on the
// board, where the give-up finds it and hands it back. No thread per wait.
#include "server/rpc/waiting_calls.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <memory>
#include <thread>
#include <vector>

namespace valet::rpc {
namespace {

using std::chrono::milliseconds;
using std::chrono::steady_clock;

// What one wait heard, and when it ended.
struct Outcome {
  std::mutex mu;
  std::condition_variable cv;
  int granted = 0;
  int gave_up = 0;
  WaitEnd end = WaitEnd::kDeadline;

  void Granted() {
    std::lock_guard lock(mu);
    ++granted;
    cv.notify_all();
  }
  void GaveUp(WaitEnd why) {
    std::lock_guard lock(mu);
    ++gave_up;
    end = why;
    cv.notify_all();
  }
  bool AwaitEnd(milliseconds timeout = milliseconds(10000)) {
    std::unique_lock lock(mu);
    return cv.wait_for(lock, timeout, [&] { return granted + gave_up > 0; });
  }
};

class WaitingCallsTest : public ::testing::Test {
 protected:
  WaitingCalls::Waiter WaiterFor(RequestId request, steady_clock::time_point until, Outcome& out) {
    WaitingCalls::Waiter w;
    w.request = request;
    w.until = until;
    w.context = &context_;
    w.granted = [&out](const Grant&) { out.Granted(); };
    w.gave_up = [&out](WaitEnd why) { out.GaveUp(why); };
    return w;
  }

  static Grant GrantOf(RequestId request) {
    Grant g;
    g.grant_id = request * 10;
    g.path = {1, 2};
    return g;
  }

  grpc::ServerContext context_;  // never cancelled: no call behind it
  GrantBoard board_;
  CallWorkers workers_{2};
  std::atomic<bool> accepting_{true};
  WaitingCalls waits_{board_, workers_, [this] { return accepting_.load(); }};
};

TEST_F(WaitingCallsTest, AGrantEndsTheWaitOnce) {
  Outcome out;
  waits_.Add(WaiterFor(7, steady_clock::now() + std::chrono::hours(1), out));
  EXPECT_EQ(waits_.size(), 1u);
  board_.Post(7, GrantOf(7));
  ASSERT_TRUE(out.AwaitEnd());
  EXPECT_EQ(out.granted, 1);
  EXPECT_EQ(out.gave_up, 0);
  EXPECT_EQ(waits_.size(), 0u);
  EXPECT_FALSE(board_.Take(7)) << "a delivered grant was also left on the board";
}

// The Reserve reply and the promotion race: the grant is posted before the
// call registers its wait.
TEST_F(WaitingCallsTest, AGrantPostedBeforeTheWaitIsDeliveredAtOnce) {
  Outcome out;
  board_.Post(8, GrantOf(8));
  waits_.Add(WaiterFor(8, steady_clock::now() + std::chrono::hours(1), out));
  ASSERT_TRUE(out.AwaitEnd());
  EXPECT_EQ(out.granted, 1);
}

TEST_F(WaitingCallsTest, TheDeadlineEndsTheWaitWithoutPolling) {
  Outcome out;
  const auto until = steady_clock::now() + milliseconds(50);
  waits_.Add(WaiterFor(9, until, out));
  ASSERT_TRUE(out.AwaitEnd());
  EXPECT_GE(steady_clock::now(), until);
  EXPECT_EQ(out.gave_up, 1);
  EXPECT_EQ(out.end, WaitEnd::kDeadline);
  // A grant after the give-up stays on the board for the give-up to hand back.
  board_.Post(9, GrantOf(9));
  EXPECT_TRUE(board_.Take(9));
  EXPECT_EQ(out.granted, 0);
}

TEST_F(WaitingCallsTest, ACancelledCallGivesUp) {
  Outcome out;
  waits_.Add(WaiterFor(10, steady_clock::now() + std::chrono::hours(1), out));
  waits_.Cancelled(10);
  ASSERT_TRUE(out.AwaitEnd());
  EXPECT_EQ(out.end, WaitEnd::kCancelled);
}

TEST_F(WaitingCallsTest, ADrainEndsEveryWait) {
  constexpr int kWaits = 1000;
  std::vector<std::unique_ptr<Outcome>> outs;
  for (int i = 0; i < kWaits; ++i) {
    outs.push_back(std::make_unique<Outcome>());
    waits_.Add(WaiterFor(100 + i, steady_clock::now() + std::chrono::hours(1), *outs.back()));
  }
  accepting_ = false;
  waits_.Wake();
  for (auto& out : outs) {
    ASSERT_TRUE(out->AwaitEnd());
    EXPECT_EQ(out->gave_up, 1);
    EXPECT_EQ(out->end, WaitEnd::kNotAccepting);
  }
}

// Grants and deadlines land in the same moment, thousands of times: each
// wait ends once, and a grant that lost is on the board, never dropped.
TEST_F(WaitingCallsTest, AGrantRacingTheDeadlineIsAnsweredOnceAndNeverLost) {
  constexpr int kRounds = 2000;
  std::vector<std::unique_ptr<Outcome>> outs;  // kept: a second answer would come late
  int lost = 0;
  int gave_up = 0;
  for (int i = 0; i < kRounds; ++i) {
    outs.push_back(std::make_unique<Outcome>());
    Outcome& out = *outs.back();
    const RequestId request = 10000 + i;
    // The grant lands from 200 µs before to 200 µs after the deadline,
    // both timed from one moment taken once the writer thread is running:
    // starting a thread (slow under TSan) is no part of the race, so on a
    // slow machine both sides are late alike and either can still win.
    std::atomic<bool> ready = false;
    std::atomic<std::int64_t> start_ns = 0;
    std::thread writer([&] {
      ready = true;
      while (start_ns.load() == 0) std::this_thread::yield();
      const steady_clock::time_point start{std::chrono::nanoseconds(start_ns.load())};
      std::this_thread::sleep_until(start + std::chrono::microseconds((i * 7) % 400));
      board_.Post(request, GrantOf(request));
    });
    while (!ready) std::this_thread::yield();
    const steady_clock::time_point start = steady_clock::now();
    waits_.Add(WaiterFor(request, start + std::chrono::microseconds(200), out));
    start_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(start.time_since_epoch()).count();
    ASSERT_TRUE(out.AwaitEnd());
    writer.join();
    bool given_up = false;
    {
      std::lock_guard lock(out.mu);
      given_up = out.gave_up > 0;
    }
    if (given_up) {
      ++gave_up;
      // The give-up's own look: the grant must be there (possibly a moment later).
      if (!board_.Wait(request, steady_clock::now() + std::chrono::seconds(5))) ++lost;
    }
  }
  waits_.Stop();
  workers_.Stop();  // runs any stray second answer before judging
  int both = 0;
  for (auto& out : outs) both += out->granted + out->gave_up > 1;
  EXPECT_EQ(both, 0);
  EXPECT_EQ(lost, 0) << "of " << gave_up << " give-ups";
  EXPECT_GT(gave_up, 0) << "no deadline won: the race was not run";
  EXPECT_LT(gave_up, kRounds) << "no grant won: the race was not run";
}

}  // namespace
}  // namespace valet::rpc
