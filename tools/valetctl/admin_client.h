// valetctl's connection to valet.v1.Admin, and the one place where a failed
// call becomes an exit code and a message that says what to do about it.
#ifndef VALET_TOOLS_VALETCTL_ADMIN_CLIENT_H_
#define VALET_TOOLS_VALETCTL_ADMIN_CLIENT_H_

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "tools/valetctl/outcome.h"
#include "transport/client_channel.h"
#include "valet/v1/admin.grpc.pb.h"

namespace valet::ctl {

// How to reach the server, resolved once from the global flags
// (--tls-*, --token-file, $VALET_OPERATOR_TOKEN) before a command runs.
// Plain data: no gRPC object exists before the command (watch blocks
// signals before gRPC starts its threads).
struct Connection {
  transport::ClientTlsPem tls;      // not enabled: plaintext
  std::optional<std::string> token;  // sent as a bearer token
};

// "NOT_FOUND" for NOT_FOUND: the name an operator looks up in the docs.
std::string_view CodeName(grpc::StatusCode code);

class AdminClient {
 public:
  AdminClient(std::string address, std::chrono::milliseconds timeout, Connection connection = {});

  v1::Admin::Stub& stub() { return *stub_; }
  const std::string& address() const { return address_; }
  // True once the channel has a live connection to the server.
  bool Connected() const { return channel_->GetState(false) == GRPC_CHANNEL_READY; }

  // Gives a unary call or a bounded stream its deadline, and the operator
  // token (Authorize). Calls fail fast when nothing listens (no
  // wait-for-ready), so "unreachable" is quick.
  void Prepare(grpc::ClientContext& context) const;
  // Adds `authorization: Bearer TOKEN` when a token was given; for calls
  // without a deadline (watch).
  void Authorize(grpc::ClientContext& context) const;
  // As Prepare, but with `token` (none: no token at all) instead of the
  // connection's: the dashboard's actions carry the operator token the
  // person gave the page, not the one the dashboard reads with.
  void PrepareAs(grpc::ClientContext& context, const std::optional<std::string>& token) const;

  // `rpc` failed with `status`: the exit code (3 when the server could not
  // be reached, 1 when it refused) and a message naming cause and fix.
  Outcome Failed(std::string_view rpc, const grpc::Status& status);

 private:
  std::string address_;
  std::chrono::milliseconds timeout_;
  Connection connection_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::Admin::Stub> stub_;
};

}  // namespace valet::ctl

#endif  // VALET_TOOLS_VALETCTL_ADMIN_CLIENT_H_
