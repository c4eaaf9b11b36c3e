// The Drive outbox's contract with the threads that keep its sink after the
// stream ended (issue 15's use-after-free): once Close() has returned, it
// never touches the call again — no write, no cancel — however many other
// threads still call Cancel() or Push() on it.
#include "server/rpc/drive_outbox.h"

#include <gtest/gtest.h>

#include <atomic>
#include <memory>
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

TEST(DriveOutboxTest, WritesEveryQueuedCommandInOrderBeforeClosing) {
  std::vector<std::string> written;  // only the outbox's writer thread appends
  DriveOutbox out([&](const v1::ServerCommand& c) {
    written.push_back(c.pause().reason());
    return true;
  }, [] {});
  ASSERT_TRUE(out.Greet(PauseCommand("welcome")));
  for (int i = 0; i < 100; ++i) ASSERT_TRUE(out.Push(PauseCommand(std::to_string(i))));
  out.Close();
  ASSERT_EQ(written.size(), 101u);
  EXPECT_EQ(written[0], "welcome");
  for (int i = 0; i < 100; ++i) EXPECT_EQ(written[i + 1], std::to_string(i));
  EXPECT_FALSE(out.Push(PauseCommand("late"))) << "a push after Close must be refused";
}

// A hand-over pushed for a car between its registration and its welcome
// (crash_storm_test's cars saw a Cleared as their first command) waits for
// the welcome; an outbox closed before any welcome writes nothing.
TEST(DriveOutboxTest, TheWelcomeIsWrittenFirstWhateverWasPushedBeforeIt) {
  std::vector<std::string> written;
  {
    DriveOutbox out([&](const v1::ServerCommand& c) {
      written.push_back(c.pause().reason());
      return true;
    }, [] {});
    ASSERT_TRUE(out.Push(PauseCommand("early")));
    ASSERT_TRUE(out.Greet(PauseCommand("welcome")));
    EXPECT_FALSE(out.Greet(PauseCommand("again"))) << "one welcome per stream";
    ASSERT_TRUE(out.Push(PauseCommand("late")));
    out.Close();
  }
  EXPECT_EQ(written, (std::vector<std::string>{"welcome", "early", "late"}));
  written.clear();
  DriveOutbox never([&](const v1::ServerCommand& c) {
    written.push_back(c.pause().reason());
    return true;
  }, [] {});
  ASSERT_TRUE(never.Push(PauseCommand("before a welcome that never comes")));
  never.Close();
  EXPECT_TRUE(written.empty());
}

TEST(DriveOutboxTest, ABrokenStreamRefusesFurtherPushes) {
  std::atomic<int> writes{0};
  DriveOutbox out([&](const v1::ServerCommand&) {
    ++writes;
    return false;  // the car is gone
  }, [] {});
  ASSERT_TRUE(out.Greet(PauseCommand("welcome")));
  ASSERT_TRUE(out.Push(PauseCommand("first")));
  // The writer marks the stream broken after its first failed write.
  for (int i = 0; i < 1000 && out.Push(PauseCommand("more")); ++i) {
    std::this_thread::yield();
  }
  EXPECT_FALSE(out.Push(PauseCommand("after the break")));
  out.Close();
  EXPECT_GE(writes.load(), 1);
}

TEST(DriveOutboxTest, CancelBeforeCloseCancelsTheCall) {
  std::atomic<int> cancels{0};
  DriveOutbox out([](const v1::ServerCommand&) { return true; }, [&] { ++cancels; });
  out.Cancel();
  EXPECT_EQ(cancels.load(), 1);
  out.Close();
  out.Cancel();
  EXPECT_EQ(cancels.load(), 1) << "Cancel after Close reached the call";
}

// The race as it happens in the server: the Drive handler closes its outbox
// and returns (gRPC then frees the ServerContext) while the heartbeat
// watchdog or a reconnecting car's hello cancels the same sink from another
// thread. `gone` plays the freed context: a cancel that sees it set is the
// use after free.
TEST(DriveOutboxTest, CancelRacingCloseNeverReachesAFinishedCall) {
  constexpr int kStreams = 2000;
  std::atomic<int> after_free{0};
  std::atomic<int> cancels{0};
  for (int i = 0; i < kStreams; ++i) {
    auto gone = std::make_shared<std::atomic<bool>>(false);
    auto out = std::make_shared<DriveOutbox>(
        [](const v1::ServerCommand&) { return true; },
        [gone, &after_free, &cancels] {
          ++cancels;
          if (gone->load()) ++after_free;
        });
    std::atomic<bool> started{false};
    std::thread watchdog([out, &started] {
      started = true;
      for (int k = 0; k < 50; ++k) out->Cancel();  // the sink outlives the handler
    });
    while (!started) std::this_thread::yield();
    out->Close();   // the handler's last step ...
    *gone = true;   // ... and then gRPC frees the call
    watchdog.join();
  }
  EXPECT_EQ(after_free.load(), 0) << "of " << cancels.load() << " cancels";
  EXPECT_GT(cancels.load(), 0) << "no cancel raced a live call: the test tested nothing";
}

}  // namespace
}  // namespace valet::rpc
