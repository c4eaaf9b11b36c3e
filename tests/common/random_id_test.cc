// RandomHexId: 32 hex digits, and no repeats, on one thread or several.
#include "common/random_id.h"

#include <gtest/gtest.h>

#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

namespace valet {
namespace {

bool IsLowerHex(const std::string& s) {
  for (const char c : s) {
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  }
  return true;
}

TEST(RandomHexId, Is32LowerCaseHexDigits) {
  for (int i = 0; i < 100; ++i) {
    const std::string id = RandomHexId();
    EXPECT_EQ(id.size(), 32u) << id;
    EXPECT_TRUE(IsLowerHex(id)) << id;
  }
}

TEST(RandomHexId, TenThousandAreDistinct) {
  std::set<std::string> ids;
  for (int i = 0; i < 10'000; ++i) ids.insert(RandomHexId());
  EXPECT_EQ(ids.size(), 10'000u);
}

TEST(RandomHexId, ThreadsDrawDistinctIds) {
  constexpr int kThreads = 4;
  constexpr int kEach = 2'500;
  std::mutex mu;
  std::set<std::string> ids;
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&] {
      std::vector<std::string> mine;
      for (int i = 0; i < kEach; ++i) mine.push_back(RandomHexId());
      std::lock_guard lock(mu);
      ids.insert(mine.begin(), mine.end());
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(ids.size(), static_cast<std::size_t>(kThreads * kEach));
}

}  // namespace
}  // namespace valet
