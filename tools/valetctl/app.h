// valetctl as a function of its command line, so tests can run it in-process
// as well as the binary: returns the exit code (see outcome.h).
#ifndef VALET_TOOLS_VALETCTL_APP_H_
#define VALET_TOOLS_VALETCTL_APP_H_

#include <ostream>

namespace valet::ctl {

int RunValetctl(int argc, const char* const* argv, std::ostream& out, std::ostream& err);

}  // namespace valet::ctl

#endif  // VALET_TOOLS_VALETCTL_APP_H_
