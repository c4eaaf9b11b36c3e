// What a valetctl command ends with: an exit code a script can branch on and,
// when it failed, one message that names the cause and the fix.
#ifndef VALET_TOOLS_VALETCTL_OUTCOME_H_
#define VALET_TOOLS_VALETCTL_OUTCOME_H_

#include <string>
#include <utility>

namespace valet::ctl {

enum class Exit {
  kOk = 0,
  kRefused = 1,      // the server (or the audit log) said no
  kUsage = 2,        // the command line is wrong
  kUnreachable = 3,  // no valet-server answered at --server
};

struct Outcome {
  Exit exit = Exit::kOk;
  std::string message;  // empty when ok

  bool ok() const { return exit == Exit::kOk; }
  static Outcome Ok() { return {}; }
  static Outcome Refused(std::string m) { return {Exit::kRefused, std::move(m)}; }
  static Outcome Usage(std::string m) { return {Exit::kUsage, std::move(m)}; }
  static Outcome Unreachable(std::string m) { return {Exit::kUnreachable, std::move(m)}; }
};

}  // namespace valet::ctl

#endif  // VALET_TOOLS_VALETCTL_OUTCOME_H_
