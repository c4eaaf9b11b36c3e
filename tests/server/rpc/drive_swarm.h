// The synthetic swarm moved to support/ (valet_swarm) so valet-bench drives
// the same cars; the tests keep their name for it.
#ifndef VALET_TESTS_SERVER_RPC_DRIVE_SWARM_H_
#define VALET_TESTS_SERVER_RPC_DRIVE_SWARM_H_

#include "support/swarm.h"

namespace valet::testing {

using support::DriveSwarm;

}  // namespace valet::testing

#endif  // VALET_TESTS_SERVER_RPC_DRIVE_SWARM_H_
