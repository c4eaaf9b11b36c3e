// Sending a connected car to a target vertex: plan from where it stands,
// reserve (waiting FIFO when the path conflicts), and tell it `navigate` once
// granted — now, or later from the ledger's grant callback. Shared by
// Admin.SendCar and the parking manager.
#ifndef VALET_SERVER_RPC_DISPATCH_H_
#define VALET_SERVER_RPC_DISPATCH_H_

#include <string>

#include "common/status.h"
#include "server/rpc/rpc_core.h"

namespace valet::rpc {

// The connected session of a car the ledger knows. NOT_FOUND unknown car;
// FAILED_PRECONDITION no open Drive stream.
Result<CarSession> ConnectedCar(RpcCore& core, const std::string& car_id);

// `why` travels in the navigate command. Errors: those of ConnectedCar, the
// lot not accepting work, planning and the ledger's Reserve.
Result<ReserveOutcome> DispatchCar(RpcCore& core, const std::string& car_id, VertexId target,
                                   const std::string& why);

}  // namespace valet::rpc

#endif  // VALET_SERVER_RPC_DISPATCH_H_
