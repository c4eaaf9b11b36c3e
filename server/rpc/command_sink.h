// Where the server's commands to one car go: its Drive stream. Kept as an
// interface so the session registry, the dispatcher and the ledger's grant
// callbacks can push without knowing the stream type, and without blocking.
#ifndef VALET_SERVER_RPC_COMMAND_SINK_H_
#define VALET_SERVER_RPC_COMMAND_SINK_H_

#include "valet/v1/fleet.pb.h"

namespace valet::rpc {

class CommandSink {
 public:
  virtual ~CommandSink() = default;
  // Queues `command` for the car; never blocks (the ledger's writer thread
  // calls this from on_granted). False when the stream has ended.
  virtual bool Push(v1::ServerCommand command) = 0;
  // Ends the stream from the server's side (car lost, session fenced, drain).
  virtual void Cancel() = 0;
};

}  // namespace valet::rpc

#endif  // VALET_SERVER_RPC_COMMAND_SINK_H_
