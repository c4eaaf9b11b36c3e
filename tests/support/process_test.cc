// The child-process runner against /bin/sh: a chatty child never blocks,
// exit codes and signals come back, stderr goes where it was asked to.
#include "support/process.h"

#include <gtest/gtest.h>
#include <signal.h>

#include <cerrno>
#include <chrono>

#include "tests/support/temp_dir.h"

namespace valet::support {
namespace {

using testing::TempDir;

using namespace std::chrono_literals;

// Only a failing test waits this long.
constexpr auto kDeadline = 60s;

std::unique_ptr<ChildProcess> Shell(const std::string& script, const std::string& log = "",
                                    const std::string& prefix = "") {
  std::string why;
  auto child = ChildProcess::Start(
      {.binary = "/bin/sh", .args = {"-c", script}, .log = log, .listening_prefix = prefix},
      &why);
  EXPECT_TRUE(child) << why;
  return child;
}

// Regression: the runner once read stdout only up to the listening line, so
// a child printing more than a pipe holds (64 KiB) blocked forever.
TEST(ChildProcessTest, AChildPrintingMoreThanAPipeHoldsAfterItsReadyLineExits0) {
  // 100 000 lines of 11 bytes: 1.1 MB, more than 1 MiB.
  auto child = Shell("echo 'ready on 127.0.0.1:7'; yes 0123456789 | head -n 100000; echo the-end",
                     "", "ready on ");
  ASSERT_TRUE(child);
  EXPECT_EQ(child->address(), "127.0.0.1:7");
  EXPECT_EQ(child->Wait(kDeadline), std::optional<int>(0));
  const std::string out = child->Stdout();
  EXPECT_GT(out.size(), std::size_t{1} << 20);
  EXPECT_EQ(out.rfind("ready on 127.0.0.1:7\n", 0), 0u);
  ASSERT_GE(out.size(), 8u);
  EXPECT_EQ(out.substr(out.size() - 8), "the-end\n");
}

TEST(ChildProcessTest, StderrGoesToTheLogFileOrElseIsKeptInMemory) {
  TempDir dir;
  const std::string log = dir.File("child.log");
  auto to_file = Shell("echo one >&2; echo two", log);
  ASSERT_TRUE(to_file);
  EXPECT_EQ(to_file->Wait(kDeadline), std::optional<int>(0));
  EXPECT_EQ(to_file->Log(), "one\n");
  EXPECT_EQ(to_file->Stdout(), "two\n");

  auto in_memory = Shell("echo three >&2; exit 4");
  ASSERT_TRUE(in_memory);
  EXPECT_EQ(in_memory->Wait(kDeadline), std::optional<int>(4));
  EXPECT_EQ(in_memory->Log(), "three\n");
}

TEST(ChildProcessTest, WaitsForTextOnEitherStreamWhileTheChildRuns) {
  TempDir dir;
  for (const std::string& log : {std::string(), dir.File("child.log")}) {
    // It prints on both streams, then sleeps until it is stopped.
    auto child = Shell("echo started >&2; echo beat; exec sleep 600", log);
    ASSERT_TRUE(child);
    EXPECT_TRUE(child->WaitForLog("started", kDeadline)) << log;
    EXPECT_TRUE(child->WaitForStdout("beat", kDeadline)) << log;
    EXPECT_TRUE(child->Alive());
    EXPECT_EQ(child->Stop(SIGTERM, kDeadline), std::optional<int>(128 + SIGTERM));
    EXPECT_FALSE(child->Alive());
    EXPECT_FALSE(child->WaitForStdout("never printed", 10ms));
  }
}

TEST(ChildProcessTest, WaitTimesOutOnARunningChildAndDestructionKillsIt) {
  auto child = Shell("exec sleep 600");
  ASSERT_TRUE(child);
  const pid_t pid = child->pid();
  EXPECT_EQ(child->Wait(50ms), std::nullopt);
  child.reset();
  // Killed and reaped: no such process any more.
  EXPECT_EQ(kill(pid, 0), -1);
  EXPECT_EQ(errno, ESRCH);
}

TEST(ChildProcessTest, AWrongFirstLineIsRefusedSayingWhatItWas) {
  std::string why;
  auto child = ChildProcess::Start({.binary = "/bin/sh",
                                    .args = {"-c", "echo hello; echo oops >&2"},
                                    .listening_prefix = "listening on "},
                                   &why);
  EXPECT_FALSE(child);
  EXPECT_NE(why.find("did not say \"listening on "), std::string::npos) << why;
  EXPECT_NE(why.find("hello"), std::string::npos) << why;

  auto missing = ChildProcess::Start({.binary = "/nonexistent/valet-nothing"}, &why);
  EXPECT_FALSE(missing);
  EXPECT_NE(why.find("/nonexistent/valet-nothing"), std::string::npos) << why;
}

TEST(RunProcessTest, CapturesBothStreamsTheExitCodeAndTheEnvironment) {
  const ProcessResult r = RunProcess({"/bin/sh", "-c", "echo \"$VALET_X\"; echo err >&2; exit 3"},
                                     kDeadline, {"VALET_X=from-the-test"});
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_EQ(r.out, "from-the-test\n");
  EXPECT_EQ(r.err, "err\n");
}

TEST(RunProcessTest, KillsAChildPastItsTimeoutAndSaysSo) {
  const ProcessResult r = RunProcess({"/bin/sh", "-c", "exec sleep 600"}, 100ms);
  EXPECT_EQ(r.exit_code, 128 + SIGKILL);
  EXPECT_NE(r.err.find("[test: killed after 100 ms]"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace valet::support
