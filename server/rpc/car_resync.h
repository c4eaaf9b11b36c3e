// Resyncing a car on the vertex its robot stands on (issue 20; rules.h C4
// for an operator's Admin.ResyncCar, C5 for the server's own after
// OFF_PATH): the ledger decides from the car's last reported pose; when it
// did, the car hears ServerCommand.resync on its Drive stream, the parking
// manager ends the mission the car can no longer drive, and operators see a
// "resynced" car event.
#ifndef VALET_SERVER_RPC_CAR_RESYNC_H_
#define VALET_SERVER_RPC_CAR_RESYNC_H_

#include <string>

#include "server/rpc/rpc_core.h"

namespace valet::rpc {

// NOT_FOUND unknown car or vertex; FAILED_PRECONDITION not connected, or
// the ledger's refusals (rules.h C4, C5). Changes nothing on error.
Result<ResyncOutcome> ResyncCar(RpcCore& core, const std::string& car_id, VertexId vertex,
                                const std::string& reason, bool automatic);

}  // namespace valet::rpc

#endif  // VALET_SERVER_RPC_CAR_RESYNC_H_
