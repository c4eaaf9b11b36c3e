// The Drive outbox's contract with its transport and with the threads that
// keep its sink after the stream ended (issue 15's use-after-free): the call
// is finished exactly once, and once it is, the outbox never touches it
// again — no write, no read, no second finish — however many other threads
// still call Cancel() or Push() on it.
#include "server/rpc/drive_outbox.h"

#include <gtest/gtest.h>

#include <atomic>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace valet::rpc {
namespace {

v1::ServerCommand PauseCommand(const std::string& why) {
  v1::ServerCommand c;
  c.mutable_pause()->set_reason(why);
  return c;
}

// A transport that completes every write inline, as gRPC may: the outbox
// is re-entered from inside its own start_write.
struct InlineTransport {
  std::vector<std::string> written;
  std::vector<grpc::StatusCode> finishes;
  bool write_ok = true;
  std::shared_ptr<DriveOutbox> out;

  InlineTransport() {
    DriveOutbox::Transport t;
    t.start_write = [this](const v1::ServerCommand* c) {
      written.push_back(c->pause().reason());
      out->WriteDone(write_ok);
    };
    t.finish = [this](const grpc::Status& s) { finishes.push_back(s.error_code()); };
    out = std::make_shared<DriveOutbox>(std::move(t));
  }
};

TEST(DriveOutboxTest, WritesEveryQueuedCommandInOrderThenFinishesOnce) {
  InlineTransport t;
  ASSERT_TRUE(t.out->Greet(PauseCommand("welcome")));
  for (int i = 0; i < 100; ++i) ASSERT_TRUE(t.out->Push(PauseCommand(std::to_string(i))));
  EXPECT_TRUE(t.finishes.empty()) << "finished before Close";
  t.out->Close();
  t.out->Close();
  ASSERT_EQ(t.written.size(), 101u);
  EXPECT_EQ(t.written[0], "welcome");
  for (int i = 0; i < 100; ++i) EXPECT_EQ(t.written[i + 1], std::to_string(i));
  EXPECT_EQ(t.finishes, std::vector<grpc::StatusCode>{grpc::StatusCode::OK});
  EXPECT_FALSE(t.out->Push(PauseCommand("late"))) << "a push after Close must be refused";
  EXPECT_TRUE(t.out->finished());
}

// A hand-over pushed for a car between its registration and its welcome
// (crash_storm_test's cars saw a Cleared as their first command) waits for
// the welcome; an outbox closed before any welcome writes nothing.
TEST(DriveOutboxTest, TheWelcomeIsWrittenFirstWhateverWasPushedBeforeIt) {
  InlineTransport t;
  ASSERT_TRUE(t.out->Push(PauseCommand("early")));
  EXPECT_TRUE(t.written.empty()) << "written before the welcome";
  ASSERT_TRUE(t.out->Greet(PauseCommand("welcome")));
  EXPECT_FALSE(t.out->Greet(PauseCommand("again"))) << "one welcome per stream";
  ASSERT_TRUE(t.out->Push(PauseCommand("late")));
  t.out->Close();
  EXPECT_EQ(t.written, (std::vector<std::string>{"welcome", "early", "late"}));

  InlineTransport never;
  ASSERT_TRUE(never.out->Push(PauseCommand("before a welcome that never comes")));
  never.out->Close();
  EXPECT_TRUE(never.written.empty());
  EXPECT_EQ(never.finishes.size(), 1u);
}

TEST(DriveOutboxTest, ABrokenStreamRefusesFurtherPushesAndFinishesOnClose) {
  InlineTransport t;
  t.write_ok = false;  // the car is gone
  ASSERT_TRUE(t.out->Greet(PauseCommand("welcome")));
  EXPECT_FALSE(t.out->Push(PauseCommand("after the break")));
  EXPECT_EQ(t.written.size(), 1u);
  EXPECT_TRUE(t.finishes.empty()) << "the reader ends the call, not a failed write";
  t.out->Close();
  EXPECT_EQ(t.finishes.size(), 1u);
}

TEST(DriveOutboxTest, CancelFinishesTheCallAtOnceAndOnlyOnce) {
  InlineTransport t;
  ASSERT_TRUE(t.out->Greet(PauseCommand("welcome")));
  t.out->Cancel();
  EXPECT_EQ(t.finishes, std::vector<grpc::StatusCode>{grpc::StatusCode::CANCELLED});
  EXPECT_FALSE(t.out->Push(PauseCommand("after the cancel")));
  bool read = false;
  EXPECT_FALSE(t.out->WhileOpen([&] { read = true; }));
  EXPECT_FALSE(read) << "a read started on a finished call";
  t.out->Cancel();
  t.out->Close();
  EXPECT_EQ(t.finishes.size(), 1u);
}

// A car that stopped reading: its write never completes, and a cancel must
// still end the call (a watchdog sweeping it would otherwise wait forever).
TEST(DriveOutboxTest, CancelDoesNotWaitForAWriteThatNeverCompletes) {
  int finishes = 0;
  DriveOutbox::Transport t;
  t.start_write = [](const v1::ServerCommand*) {};  // no completion, ever
  t.finish = [&](const grpc::Status&) { ++finishes; };
  DriveOutbox out(std::move(t));
  ASSERT_TRUE(out.Greet(PauseCommand("welcome")));
  ASSERT_TRUE(out.Push(PauseCommand("stuck behind the welcome")));
  out.Close();
  EXPECT_EQ(finishes, 0) << "finished with a write in flight on Close";
  out.Cancel();
  EXPECT_EQ(finishes, 1);
}

// The race as it happens in the server: writes complete on gRPC's threads,
// the stream's reader ends the call, and the heartbeat watchdog or a
// reconnecting car cancels the same sink from other threads, thousands of
// times. `gone` plays the freed call: any write, read or finish that sees it
// set is the use after free. Run under TSan in scripts/test.
TEST(DriveOutboxTest, NothingReachesTheCallAfterItFinished) {
  constexpr int kStreams = 2000;
  std::atomic<int> after_finish{0};
  std::atomic<int> double_finish{0};
  std::atomic<int> cancelled_live{0};
  for (int i = 0; i < kStreams; ++i) {
    auto gone = std::make_shared<std::atomic<bool>>(false);
    // The completion queue: writes complete on their own thread.
    std::mutex mu;
    std::condition_variable cv;
    std::deque<bool> pending;
    bool stop = false;
    std::shared_ptr<DriveOutbox> out;
    DriveOutbox::Transport t;
    t.start_write = [&, gone](const v1::ServerCommand*) {
      if (gone->load()) ++after_finish;
      std::lock_guard lock(mu);
      pending.push_back(true);
      cv.notify_one();
    };
    t.finish = [&, gone](const grpc::Status& s) {
      if (gone->exchange(true)) ++double_finish;
      if (s.error_code() == grpc::StatusCode::CANCELLED) ++cancelled_live;
    };
    out = std::make_shared<DriveOutbox>(std::move(t));
    std::thread completer([&] {
      std::unique_lock lock(mu);
      while (true) {
        cv.wait(lock, [&] { return stop || !pending.empty(); });
        if (pending.empty()) return;
        pending.pop_front();
        lock.unlock();
        out->WriteDone(true);
        lock.lock();
      }
    });
    std::atomic<bool> started{false};
    std::thread watchdog([out, &started] {
      started = true;
      for (int k = 0; k < 20; ++k) {
        out->Push(PauseCommand("pushed by the manager"));
        out->Cancel();  // the sink outlives the call
      }
    });
    out->Greet(PauseCommand("welcome"));  // refused if the watchdog cancelled first
    while (!started) std::this_thread::yield();
    for (int k = 0; k < 5; ++k) {
      out->WhileOpen([&, gone] {
        if (gone->load()) ++after_finish;  // the next read
      });
    }
    out->Close();  // the reader's end
    watchdog.join();
    {
      std::lock_guard lock(mu);
      stop = true;
    }
    cv.notify_one();
    completer.join();
    ASSERT_TRUE(gone->load()) << "stream " << i << " never finished";
  }
  EXPECT_EQ(after_finish.load(), 0);
  EXPECT_EQ(double_finish.load(), 0);
  EXPECT_GT(cancelled_live.load(), 0) << "no cancel raced a live call: the test tested nothing";
}

}  // namespace
}  // namespace valet::rpc
