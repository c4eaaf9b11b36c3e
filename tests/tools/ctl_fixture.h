// A real valet-server (temp database, port 0, seed-16 with a heartbeat
// timeout long enough that test cars need no heartbeats) and the valetctl
// binary run against it as an operator would.
#ifndef VALET_TESTS_TOOLS_CTL_FIXTURE_H_
#define VALET_TESTS_TOOLS_CTL_FIXTURE_H_

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tests/support/temp_dir.h"
#include "tests/support/process.h"
#include "tests/tools/test_car.h"

namespace valet::testing {

class CtlTest : public ::testing::Test {
 protected:
  // Only a failing test waits this long.
  static constexpr std::chrono::seconds kWait{30};

  void SetUp() override { StartServer(); }

  void TearDown() override {
    if (server_ && HasFailure()) std::cerr << "---- valet-server stderr\n" << server_->Log();
    server_.reset();
  }

  // `extra`: more valet-server flags.
  void StartServer(const std::vector<std::string>& extra = {}) {
    lot_ = dir_.Write("lot.toml",
                      "name = \"seed-16\"\ngraph = \"" + std::string(VALET_SOURCE_DIR) +
                          "/lots/seed-16.graph\"\n[roles]\ndropoff = [1]\npickup = [4]\n"
                          "charging = [13, 16]\nparking = [2, 3, 5, 8, 9, 12, 14, 15]\n"
                          "[policy]\nheartbeat_timeout_s = 3600.0\n")
               .string();
    std::vector<std::string> args = {"--listen", "127.0.0.1:0", "--db", db(), "--lot", lot_};
    args.insert(args.end(), extra.begin(), extra.end());
    std::string why;
    server_ = ChildProcess::Start({.binary = VALET_SERVER_BIN,
                                   .args = args,
                                   .listening_prefix = "valet-server listening on ",
                                   .timeout = kWait},
                                  &why);
    ASSERT_TRUE(server_) << why;
    address_ = server_->address();
  }

  // SIGTERM; the server must drain and exit 0.
  void StopServer() {
    ASSERT_TRUE(server_);
    const auto code = server_->Stop(SIGTERM, kWait);
    ASSERT_TRUE(code.has_value()) << "valet-server did not exit after SIGTERM";
    EXPECT_EQ(*code, 0) << server_->Log();
    server_.reset();
  }

  // valetctl --server ADDRESS args...
  ProcessResult Ctl(const std::vector<std::string>& args) {
    std::vector<std::string> argv = {VALETCTL_BIN, "--server", address_};
    argv.insert(argv.end(), args.begin(), args.end());
    return RunProcess(argv);
  }
  // valetctl args... (no --server: offline modes, usage errors)
  static ProcessResult CtlBare(const std::vector<std::string>& args) {
    std::vector<std::string> argv = {VALETCTL_BIN};
    argv.insert(argv.end(), args.begin(), args.end());
    return RunProcess(argv);
  }

  // `argv` kept running (valetctl watch), its stderr in memory.
  static std::unique_ptr<ChildProcess> Spawn(const std::vector<std::string>& argv) {
    std::string why;
    auto child =
        ChildProcess::Start({.binary = argv.front(), .args = {argv.begin() + 1, argv.end()}}, &why);
    EXPECT_TRUE(child) << why;
    return child;
  }

  static std::vector<nlohmann::json> JsonLines(const std::string& text) {
    std::vector<nlohmann::json> out;
    std::istringstream in(text);
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty()) continue;
      out.push_back(nlohmann::json::parse(line));  // throws (fails the test) on a bad line
    }
    return out;
  }

  static std::vector<std::string> Lines(const std::string& text) {
    std::vector<std::string> out;
    std::istringstream in(text);
    std::string line;
    while (std::getline(in, line)) out.push_back(line);
    return out;
  }

  std::unique_ptr<TestCar> Car(const std::string& id, std::int32_t vertex, double battery = 0.8) {
    auto car = std::make_unique<TestCar>(address_, id);
    const grpc::Status s = car->Open(vertex, battery);
    EXPECT_TRUE(s.ok()) << id << ": " << s.error_message();
    return car;
  }

  // A car with a grant of `path` (from its first vertex).
  std::unique_ptr<TestCar> CarWithGrant(const std::string& id, const std::vector<std::int32_t>& path,
                                        std::int64_t* grant_id = nullptr) {
    auto car = Car(id, path.front());
    v1::ReservePathReply reply;
    const grpc::Status s = car->Reserve(path, &reply);
    EXPECT_TRUE(s.ok()) << s.error_message();
    if (grant_id != nullptr) *grant_id = reply.grant().grant_id();
    return car;
  }

  // The server's --db: a SQLite file in dir_, unless a test set db_spec_
  // (a PostgreSQL URI) before StartServer.
  std::string db() const { return db_spec_.empty() ? dir_.File("valet.db") : db_spec_; }

  TempDir dir_;
  std::string db_spec_;
  std::string lot_;
  std::unique_ptr<ChildProcess> server_;
  std::string address_;
};

// A valetctl run that must succeed.
#define ASSERT_CTL_OK(result) \
  ASSERT_EQ((result).exit_code, 0) << "stdout:\n" << (result).out << "stderr:\n" << (result).err

}  // namespace valet::testing

#endif  // VALET_TESTS_TOOLS_CTL_FIXTURE_H_
