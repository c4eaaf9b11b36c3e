// The pure parts of valet-bench soak and control: how log lines are
// classified, and the reaction log written by valet-sim read back.
#include <gtest/gtest.h>

#include <filesystem>

#include "bench/control/control_bench.h"
#include "bench/soak/log_scan.h"
#include "sim_adapter/sim/reaction_log.h"

namespace valet::bench {
namespace {

TEST(LogScan, ServerLevelIsTheSecondField) {
  EXPECT_EQ(LineLevel("2025-01-02T03:04:05.678 warning event=lost car=car-3", "server"), "warning");
  EXPECT_EQ(LineLevel("2025-01-02T03:04:05.678 error event=commit_failed", "server"), "error");
  EXPECT_EQ(LineLevel("2025-01-02T03:04:05.678 critical boom", "server"), "critical");
  // A message that merely mentions a level is not one.
  EXPECT_EQ(LineLevel("2025-01-02T03:04:05.678 info event=x why=\"warning light\"", "server"), "");
}

TEST(LogScan, CarLevelIsBracketed) {
  EXPECT_EQ(LineLevel("[2025-01-02 03:04:05.678] [warning] event=obstructed", "car"), "warning");
  EXPECT_EQ(LineLevel("[2025-01-02 03:04:05.678] [error] event=cannot_start", "car"), "error");
  EXPECT_EQ(LineLevel("[2025-01-02 03:04:05.678] [info] event=arrived why=\"[warning]\"x", "car"), "");
}

TEST(LogScan, SimRefusalsAreWarnings) {
  EXPECT_EQ(LineLevel("valet-sim: client 3 connected", "sim"), "");
  EXPECT_EQ(LineLevel("valet-sim: client 3 disconnected", "sim"), "");
  EXPECT_EQ(LineLevel("valet-sim: client 3: ignored: set: no robot 9", "sim"), "warning");
  EXPECT_EQ(LineLevel("valet-sim: client 4 is not reading; skipping", "sim"), "warning");
}

TEST(LogScan, GroupsMessagesThatDifferOnlyInNumbers) {
  const auto file = std::filesystem::temp_directory_path() / "valet-bench-logscan.log";
  {
    std::ofstream out(file);
    out << "[2025-01-02 03:04:05.678] [warning] event=obstructed car=car-1 ir=1.5\n"
        << "[2025-01-02 03:04:06.001] [warning] event=obstructed car=car-12 ir=0.25\n"
        << "[2025-01-02 03:04:06.002] [info] event=arrived car=car-12\n"
        << "[2025-01-02 03:04:06.003] [error] event=cannot_start car=car-2\n";
  }
  LogScan scan;
  ScanLog(file.string(), "car", scan);
  std::filesystem::remove(file);
  EXPECT_EQ(scan.lines, 4);
  EXPECT_EQ(scan.warnings, 2);
  EXPECT_EQ(scan.errors, 1);
  ASSERT_EQ(scan.distinct.size(), 2u);
  const LogFinding& obstructed = scan.distinct.begin()->second.level == "warning"
                                     ? scan.distinct.begin()->second
                                     : scan.distinct.rbegin()->second;
  EXPECT_EQ(obstructed.count, 2);
  EXPECT_EQ(obstructed.files, "cars");
}

TEST(ReactionLog, WrittenBySimReadByBench) {
  const auto file = std::filesystem::temp_directory_path() / "valet-bench-reaction.log";
  auto log = sim::ReactionLog::Open(file.string());
  ASSERT_TRUE(log.ok()) << log.status().message();
  const auto t0 = std::chrono::steady_clock::time_point{} + std::chrono::seconds(100);
  sim::PendingReaction pending;
  (*log)->SetReceived(pending, 3, t0);  // no poses yet: nothing to answer
  sim::ReactionLog::PosesSent(pending, 41, t0);
  sim::ReactionLog::PosesSent(pending, 42, t0 + std::chrono::milliseconds(100));
  (*log)->SetReceived(pending, 3, t0 + std::chrono::microseconds(100'250));  // answers both
  (*log)->SetReceived(pending, 3, t0 + std::chrono::milliseconds(101));      // a second set: nothing
  sim::ReactionLog::PosesSent(pending, 43, t0 + std::chrono::milliseconds(200));
  (*log)->SetReceived(pending, 3, t0 + std::chrono::microseconds(201'500));
  EXPECT_EQ((*log)->samples(), 2);
  (*log)->Flush();
  int64_t bad = 0;
  const auto samples = ReadReactionLog(file.string(), &bad);
  std::filesystem::remove(file);
  EXPECT_EQ(bad, 0);
  ASSERT_EQ(samples.size(), 2u);
  // Measured from the first unanswered poses line.
  EXPECT_EQ(samples[0].tick, 41);
  EXPECT_EQ(samples[0].robot, 3);
  EXPECT_EQ(samples[0].us, 100'250);
  EXPECT_EQ(samples[0].poses, 2);
  EXPECT_EQ(samples[1].tick, 43);
  EXPECT_EQ(samples[1].us, 1'500);
  EXPECT_EQ(samples[1].poses, 1);
}

}  // namespace
}  // namespace valet::bench
