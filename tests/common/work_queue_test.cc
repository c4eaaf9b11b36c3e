// WorkQueue: nothing queued before or during Close is lost, one taker runs
// work in push order, and once drained a push is handed back to the caller.
#include "common/work_queue.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

namespace valet {
namespace {

TEST(WorkQueue, OneTakerRunsEverythingInPushOrderEvenWhenClosedAtOnce) {
  WorkQueue queue;
  std::vector<int> ran;  // only the taker touches it until join
  std::thread taker([&] {
    while (auto work = queue.TakeOne()) (*work)();
  });
  for (int i = 0; i < 1000; ++i) {
    WorkQueue::Work w = [&ran, i] { ran.push_back(i); };
    ASSERT_TRUE(queue.Push(w));
  }
  queue.Close();
  taker.join();
  ASSERT_EQ(ran.size(), 1000u);
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(ran[static_cast<std::size_t>(i)], i);
}

TEST(WorkQueue, WorkPushedWhileDrainingIsRunAndAfterDrainedIsHandedBack) {
  WorkQueue queue;
  std::vector<std::string> ran;
  WorkQueue::Work first = [&] {
    ran.push_back("first");
    // Pushed by running work after Close: a taker is still there to run it.
    WorkQueue::Work second = [&] { ran.push_back("second"); };
    EXPECT_TRUE(queue.Push(second));
  };
  ASSERT_TRUE(queue.Push(first));
  queue.Close();
  std::thread taker([&] {
    while (auto work = queue.TakeOne()) (*work)();
  });
  taker.join();
  EXPECT_EQ(ran, (std::vector<std::string>{"first", "second"}));

  bool late_ran = false;
  WorkQueue::Work late = [&] { late_ran = true; };
  EXPECT_FALSE(queue.Push(late));
  ASSERT_TRUE(late);  // still the caller's
  late();
  EXPECT_TRUE(late_ran);
  EXPECT_FALSE(queue.TakeOne().has_value());
}

TEST(WorkQueue, ManyTakersRunEachItemExactlyOnce) {
  WorkQueue queue;
  constexpr int kItems = 20000;
  std::vector<std::atomic<int>> runs(kItems);
  std::vector<std::thread> takers;
  for (int t = 0; t < 4; ++t) {
    takers.emplace_back([&] {
      while (auto work = queue.TakeOne()) (*work)();
    });
  }
  for (int i = 0; i < kItems; ++i) {
    WorkQueue::Work w = [&runs, i] { runs[static_cast<std::size_t>(i)]++; };
    ASSERT_TRUE(queue.Push(w));
  }
  queue.Close();
  for (std::thread& t : takers) t.join();
  for (int i = 0; i < kItems; ++i) ASSERT_EQ(runs[static_cast<std::size_t>(i)].load(), 1) << i;
}

TEST(WorkQueue, TakeAllReturnsTheBatchInOrderAndIsEmptyOnTimeoutOrInterrupt) {
  WorkQueue queue;
  std::vector<int> ran;
  for (int i = 0; i < 3; ++i) {
    WorkQueue::Work w = [&ran, i] { ran.push_back(i); };
    ASSERT_TRUE(queue.Push(w));
  }
  auto batch = queue.TakeAll(std::chrono::milliseconds(1));
  ASSERT_TRUE(batch.has_value());
  ASSERT_EQ(batch->size(), 3u);
  for (auto& w : *batch) w();
  EXPECT_EQ(ran, (std::vector<int>{0, 1, 2}));

  auto none = queue.TakeAll(std::chrono::milliseconds(10));
  ASSERT_TRUE(none.has_value());
  EXPECT_TRUE(none->empty());

  // Interrupted before it waits: it does not wait out its (long) timeout.
  queue.Interrupt();
  const auto asked = std::chrono::steady_clock::now();
  auto woken = queue.TakeAll(std::chrono::seconds(60));
  EXPECT_LT(std::chrono::steady_clock::now() - asked, std::chrono::seconds(30));
  ASSERT_TRUE(woken.has_value());
  EXPECT_TRUE(woken->empty());

  // Interrupted while it waits.
  std::thread interrupter([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    queue.Interrupt();
  });
  auto woken_later = queue.TakeAll(std::chrono::seconds(60));
  interrupter.join();
  EXPECT_LT(std::chrono::steady_clock::now() - asked, std::chrono::seconds(30));
  ASSERT_TRUE(woken_later.has_value());

  queue.Close();
  EXPECT_FALSE(queue.TakeAll(std::chrono::seconds(60)).has_value());
}

}  // namespace
}  // namespace valet
