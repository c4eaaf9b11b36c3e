#include "tests/sim_adapter/sim_process.h"

#include <signal.h>

#include <algorithm>
#include <iostream>
#include <thread>

namespace valet::testing {
namespace {

using Clock = std::chrono::steady_clock;

}  // namespace

std::optional<SimProcess> SimProcess::Start(std::vector<std::string> args) {
  bool has_listen = false;
  for (const auto& a : args) has_listen = has_listen || a == "--listen";
  if (!has_listen) {
    args.push_back("--listen");
    args.push_back("127.0.0.1:0");
  }
  const std::string prefix = "valet-sim listening on 127.0.0.1:";
  std::string why;
  SimProcess sim;
  sim.child_ = ChildProcess::Start({.binary = VALET_SIM_BINARY,
                                    .args = std::move(args),
                                    .listening_prefix = prefix,
                                    .timeout = kDeadline},
                                   &why);
  if (!sim.child_) {
    std::cerr << "valet-sim did not start: " << why << "\n";
    return std::nullopt;
  }
  sim.port_ = static_cast<uint16_t>(std::stoi(sim.child_->address()));
  return sim;
}

bool SimProcess::Alive() { return child_ && child_->Alive(); }

int SimProcess::Terminate(std::string* stdout_rest) {
  if (!child_) return -1;
  const std::optional<int> code = child_->Stop(SIGTERM, kDeadline);
  if (stdout_rest != nullptr) {
    const std::string out = child_->Stdout();
    *stdout_rest = out.substr(std::min(out.size(), out.find('\n') + 1));
  }
  return code && *code < 128 ? *code : -1;
}

std::string SimProcess::Stderr() const { return child_ ? child_->Log() : std::string(); }

bool Eventually(const std::function<bool()>& condition, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (!condition()) {
    if (Clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

}  // namespace valet::testing
