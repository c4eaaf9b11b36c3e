// The child-process runner (support/process.h, shared with valet-bench)
// under the names the tests use in namespace valet::testing.
#ifndef VALET_TESTS_SUPPORT_PROCESS_H_
#define VALET_TESTS_SUPPORT_PROCESS_H_

#include "support/process.h"

namespace valet::testing {

using support::ChildProcess;
using support::ProcessResult;
using support::RunProcess;

}  // namespace valet::testing

#endif  // VALET_TESTS_SUPPORT_PROCESS_H_
