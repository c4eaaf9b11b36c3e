// GrantBoard: a grant announced before anyone waits is kept for the waiter;
// a callback registered for a request gets its grant once, whichever comes
// first; forgetting a dispatch never drops a waiting call's callback.
#include "server/ledger/grant_board.h"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

namespace valet {
namespace {

Grant GrantOf(GrantId id, const std::string& car) {
  Grant g;
  g.grant_id = id;
  g.car_id = car;
  g.path = {1, 2};
  return g;
}

TEST(GrantBoard, KeepsAGrantPostedBeforeTheWaiterAndHandsItOutOnce) {
  GrantBoard board;
  board.Post(7, GrantOf(70, "car-a"));
  const auto got = board.Wait(7, std::chrono::steady_clock::now());
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->grant_id, 70u);
  EXPECT_FALSE(board.Take(7).has_value());  // taken by Wait
}

TEST(GrantBoard, WaitReturnsTheGrantPostedWhileItWaitsAndNothingAfterItsDeadline) {
  GrantBoard board;
  EXPECT_FALSE(board.Wait(3, std::chrono::steady_clock::now() + std::chrono::milliseconds(20)));
  std::thread poster([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    board.Post(3, GrantOf(30, "car-b"));
  });
  const auto got = board.Wait(3, std::chrono::steady_clock::now() + std::chrono::seconds(20));
  poster.join();
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->car_id, "car-b");
}

TEST(GrantBoard, CallbacksRunOnceWhetherRegisteredBeforeOrAfterTheGrant) {
  GrantBoard board;
  int before = 0, after = 0;
  board.WhenGranted(1, [&](const Grant& g) { before += static_cast<int>(g.grant_id); });
  board.Post(1, GrantOf(10, "car-a"));
  board.Post(2, GrantOf(20, "car-b"));
  board.Await(2, [&](const Grant& g) { after += static_cast<int>(g.grant_id); });
  EXPECT_EQ(before, 10);
  EXPECT_EQ(after, 20);
  // Neither grant stays on the board for a later taker.
  EXPECT_FALSE(board.Take(1).has_value());
  EXPECT_FALSE(board.Take(2).has_value());
}

TEST(GrantBoard, ForgetDropsOnlyTheDispatchAndStopAwaitingOnlyTheCall) {
  GrantBoard board;
  int dispatched = 0, answered = 0;
  board.WhenGranted(5, [&](const Grant&) { ++dispatched; });
  board.Forget(5);
  board.Await(6, [&](const Grant&) { ++answered; });
  board.Forget(6);  // a dispatch of request 6 never existed: the call keeps waiting
  board.Post(5, GrantOf(50, "car-a"));
  board.Post(6, GrantOf(60, "car-b"));
  EXPECT_EQ(dispatched, 0);
  EXPECT_EQ(answered, 1);
  EXPECT_TRUE(board.Take(5).has_value());  // unclaimed, so kept

  board.Await(8, [&](const Grant&) { ++answered; });
  board.StopAwaiting(8);
  board.Post(8, GrantOf(80, "car-c"));
  EXPECT_EQ(answered, 1);
  EXPECT_TRUE(board.Take(8).has_value());
}

}  // namespace
}  // namespace valet
