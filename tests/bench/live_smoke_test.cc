// Smoke runs of valet-bench soak and control with real processes, small and
// accelerated: the run completes (every process exits 0 after the ordered
// shutdown), and its JSON report parses and holds what the README promises.
// No figure is judged: these are benchmarks.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "tests/support/process.h"

namespace valet::testing {
namespace {

using json = nlohmann::json;

std::string ReadAll(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Runs valet-bench with `args` (stdout to a file), waits up to `within`;
// its exit code, or nullopt when it did not finish.
std::optional<int> RunBench(const std::string& args, const std::filesystem::path& stdout_file,
                            const std::filesystem::path& stderr_file, std::chrono::seconds within) {
  std::string why;
  auto child = ChildProcess::Start(
      {.binary = "/bin/sh",
       .args = {"-c", std::string("exec ") + VALET_BENCH_BIN + " " + args + " > " + stdout_file.string()},
       .log = stderr_file.string(),
       .listening_prefix = ""},
      &why);
  if (!child) {
    ADD_FAILURE() << why;
    return std::nullopt;
  }
  auto code = child->Wait(within);
  if (!code) child->Stop(SIGKILL, std::chrono::seconds(10));
  return code;
}

class BenchSmoke : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::path(VALET_BENCH_SCRATCH) /
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  std::string Output() const {
    return "\n--- stdout\n" + ReadAll(dir_ / "stdout.txt") + "\n--- stderr\n" + ReadAll(dir_ / "stderr.txt");
  }
  std::filesystem::path dir_;
};

TEST_F(BenchSmoke, SoakCompletesAndItsReportParses) {
  const auto report_file = dir_ / "soak.json";
  const auto code = RunBench("soak --cars 4 --sim-minutes 0.5 --sample-sim-s 10 --warmup-sim-s 5 "
                             "--tick-ms 25 --dir " + dir_.string() + " --out " + report_file.string(),
                             dir_ / "stdout.txt", dir_ / "stderr.txt", std::chrono::seconds(400));
  ASSERT_EQ(code, 0) << Output();
  const json r = json::parse(ReadAll(report_file), nullptr, /*allow_exceptions=*/false);
  ASSERT_FALSE(r.is_discarded()) << "report is not JSON" << Output();
  EXPECT_EQ(r["bench"], "soak");
  EXPECT_EQ(r["cars"], 4);
  EXPECT_TRUE(r["completed"].get<bool>()) << Output();
  // start, two samples (10 and 20 s), end at 30 s.
  ASSERT_EQ(r["samples"].size(), 4u) << r.dump(2);
  EXPECT_EQ(r["samples"].front()["label"], "start");
  EXPECT_EQ(r["samples"].back()["label"], "end");
  for (const json& s : r["samples"]) {
    EXPECT_GT(s["rss_kb"].get<int64_t>(), 0);
    EXPECT_GT(s["threads"].get<int>(), 1);
    EXPECT_GT(s["fds"].get<int>(), 2);
    EXPECT_GT(s["db_bytes"].get<int64_t>(), 0);
  }
  EXPECT_GE(r["samples"].back()["sim_s"].get<double>(), 30.0);
  for (const char* k : {"rss", "hwm", "threads", "fds", "db"}) {
    EXPECT_GT(r["ratios"][k].get<double>(), 0) << k;
  }
  // Traffic ran: cars were sent and came back; the ledger committed.
  EXPECT_GT(r["traffic"]["sent"].get<int64_t>(), 0) << r.dump(2);
  EXPECT_GT(r["traffic"]["completed"].get<int64_t>(), 0) << r.dump(2);
  EXPECT_GT(r["stats_end"]["commits"].get<int64_t>(), r["stats_start"]["commits"].get<int64_t>());
  EXPECT_EQ(r["stats_end"]["connected_cars"], 4);
  // Every process left by the ordered shutdown, with 0.
  EXPECT_EQ(r["exit_codes"]["server"], 0);
  EXPECT_EQ(r["exit_codes"]["sim"], 0);
  ASSERT_EQ(r["exit_codes"]["cars"].size(), 4u);
  for (const json& c : r["exit_codes"]["cars"]) EXPECT_EQ(c, 0);
  EXPECT_TRUE(r["logs"]["lines"].get<int64_t>() > 0);
  EXPECT_NE(ReadAll(dir_ / "stdout.txt").find("verdict: "), std::string::npos) << Output();
}

TEST_F(BenchSmoke, ControlCompletesAndItsReportParses) {
  const auto report_file = dir_ / "control.json";
  const auto code = RunBench("control --cars 1,3 --tick-ms 25 --sim-seconds 10 --warmup-sim-s 5 "
                             "--dir " + dir_.string() + " --out " + report_file.string(),
                             dir_ / "stdout.txt", dir_ / "stderr.txt", std::chrono::seconds(400));
  ASSERT_EQ(code, 0) << Output();
  const json r = json::parse(ReadAll(report_file), nullptr, /*allow_exceptions=*/false);
  ASSERT_FALSE(r.is_discarded()) << "report is not JSON" << Output();
  EXPECT_EQ(r["bench"], "control");
  ASSERT_EQ(r["cells"].size(), 2u);
  for (const json& c : r["cells"]) {
    EXPECT_TRUE(c["ok"].get<bool>()) << c.dump();
    EXPECT_EQ(c["bad_lines"], 0);
    // Every car answers (nearly) every tick: 100 ticks in 10 simulated s.
    EXPECT_GE(c["samples"].get<int64_t>(), 50 * c["cars"].get<int64_t>()) << c.dump();
    EXPECT_GT(c["p50_ms"].get<double>(), 0);
    EXPECT_LE(c["p50_ms"].get<double>(), c["p99_ms"].get<double>());
    EXPECT_LE(c["p99_ms"].get<double>(), c["max_ms"].get<double>());
  }
  // The table names both cells: tick 25 ms, 4x, 1 and 3 cars.
  const std::string table = ReadAll(dir_ / "stdout.txt");
  EXPECT_TRUE(std::regex_search(table, std::regex(R"(\|\s+25 \|\s+4\.0x \|\s+1 \|)"))) << Output();
  EXPECT_TRUE(std::regex_search(table, std::regex(R"(\|\s+25 \|\s+4\.0x \|\s+3 \|)"))) << Output();
}

}  // namespace
}  // namespace valet::testing
