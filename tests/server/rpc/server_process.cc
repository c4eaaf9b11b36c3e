#include "tests/server/rpc/server_process.h"

#include <fstream>
#include <sstream>

namespace valet::testing {

bool ServerProcess::Start(std::chrono::milliseconds timeout) {
  std::vector<std::string> args = {"--listen", "127.0.0.1:0", "--db", options_.db,
                                   "--log-level", "debug"};
  if (!options_.lot.empty()) {
    args.push_back("--lot");
    args.push_back(options_.lot);
  }
  args.insert(args.end(), options_.extra.begin(), options_.extra.end());
  child_ = ChildProcess::Start({.binary = VALET_SERVER_BIN,
                                .args = std::move(args),
                                .log = options_.log,
                                .listening_prefix = "valet-server listening on ",
                                .timeout = timeout},
                               &why_);
  if (!child_) return false;
  address_ = child_->address();
  return true;
}

std::optional<int> ServerProcess::Stop(int signal, std::chrono::milliseconds within) {
  if (!child_) return std::nullopt;
  return child_->Stop(signal, within);
}

std::optional<int> ServerProcess::AwaitExit(std::chrono::milliseconds within) {
  if (!child_) return std::nullopt;
  return child_->Wait(within);
}

std::string ServerProcess::Log() const {
  std::ifstream in(options_.log);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace valet::testing
