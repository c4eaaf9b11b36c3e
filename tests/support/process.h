// The child-process runner lives in support/process.h (valet-bench runs on
// it too). The test folders that include this path keep their testing::
// names through it; new code includes "support/process.h".
#ifndef VALET_TESTS_SUPPORT_PROCESS_H_
#define VALET_TESTS_SUPPORT_PROCESS_H_

#include "support/process.h"

namespace valet::testing {

using support::ChildProcess;
using support::ProcessResult;
using support::RunProcess;

}  // namespace valet::testing

#endif  // VALET_TESTS_SUPPORT_PROCESS_H_
