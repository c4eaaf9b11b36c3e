// What a standby valet-server serves on its address while another process
// on the same PostgreSQL database holds the lease: grpc.health.v1.Health
// with valet.v1.Fleet and valet.v1.Admin NOT_SERVING, and every other call
// (each Fleet and Admin method) answered UNAVAILABLE with a message naming
// the active's address, so a client with several --server addresses moves
// on. It holds no ledger and writes nothing.
#ifndef VALET_SERVER_RPC_STANDBY_SERVER_H_
#define VALET_SERVER_RPC_STANDBY_SERVER_H_

#include <grpcpp/generic/async_generic_service.h>
#include <grpcpp/grpcpp.h>

#include <memory>
#include <mutex>
#include <string>

#include "common/status.h"
#include "server/rpc/access_policy.h"

namespace valet::rpc {

// The UNAVAILABLE message of a standby: "valet-server standby: the active
// is at HOST:PORT" (or "…: no active yet").
std::string StandbyMessage(const std::string& active);

class StandbyServer {
 public:
  // Binds `listen` (port 0: a free one) with the same credentials an active would use.
  static Result<std::unique_ptr<StandbyServer>> Start(const std::string& listen,
                                                      const SecurityConfig& security);
  ~StandbyServer();  // stops at once

  int port() const { return port_; }
  // The active the UNAVAILABLE answers name; empty: none yet.
  void SetActive(const std::string& address);

 private:
  class Redirect;
  StandbyServer() = default;

  std::unique_ptr<Redirect> redirect_;
  std::unique_ptr<grpc::Server> server_;
  int port_ = 0;
};

}  // namespace valet::rpc

#endif  // VALET_SERVER_RPC_STANDBY_SERVER_H_
