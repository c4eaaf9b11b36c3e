#include "tools/valetctl/admin_client.h"

#include <algorithm>
#include <cctype>

#include "transport/operator_token.h"

namespace valet::ctl {
namespace {

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}


// gRPC's transport message ("failed to connect to all addresses; last error:
// UNKNOWN: ipv4:127.0.0.1:1: Failed to connect to remote host: Connection
// refused") boiled down to the cause an operator acts on.
std::string ConnectCause(const std::string& message) {
  const std::string m = Lower(message);
  if (m.find("connection refused") != std::string::npos) return "connection refused";
  if (m.find("dns") != std::string::npos || m.find("resolve") != std::string::npos) {
    return "cannot resolve the host name";
  }
  if (m.find("timeout") != std::string::npos || m.find("timed out") != std::string::npos) {
    return "connection timed out";
  }
  if (m.find("unreachable") != std::string::npos) return "network unreachable";
  return message;
}

// A handshake that failed, as gRPC words it in an UNAVAILABLE message.
bool LooksLikeTls(const std::string& message) {
  const std::string m = Lower(message);
  return m.find("ssl") != std::string::npos || m.find("tls") != std::string::npos ||
         m.find("handshake") != std::string::npos || m.find("certificate") != std::string::npos ||
         m.find("socket closed") != std::string::npos;
}

}  // namespace

std::string_view CodeName(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::CANCELLED: return "CANCELLED";
    case grpc::StatusCode::UNKNOWN: return "UNKNOWN";
    case grpc::StatusCode::INVALID_ARGUMENT: return "INVALID_ARGUMENT";
    case grpc::StatusCode::DEADLINE_EXCEEDED: return "DEADLINE_EXCEEDED";
    case grpc::StatusCode::NOT_FOUND: return "NOT_FOUND";
    case grpc::StatusCode::ALREADY_EXISTS: return "ALREADY_EXISTS";
    case grpc::StatusCode::PERMISSION_DENIED: return "PERMISSION_DENIED";
    case grpc::StatusCode::RESOURCE_EXHAUSTED: return "RESOURCE_EXHAUSTED";
    case grpc::StatusCode::FAILED_PRECONDITION: return "FAILED_PRECONDITION";
    case grpc::StatusCode::ABORTED: return "ABORTED";
    case grpc::StatusCode::OUT_OF_RANGE: return "OUT_OF_RANGE";
    case grpc::StatusCode::UNIMPLEMENTED: return "UNIMPLEMENTED";
    case grpc::StatusCode::INTERNAL: return "INTERNAL";
    case grpc::StatusCode::UNAVAILABLE: return "UNAVAILABLE";
    case grpc::StatusCode::DATA_LOSS: return "DATA_LOSS";
    case grpc::StatusCode::UNAUTHENTICATED: return "UNAUTHENTICATED";
    default: return "ERROR";
  }
}

AdminClient::AdminClient(std::string address, std::chrono::milliseconds timeout,
                         Connection connection)
    : address_(std::move(address)),
      timeout_(timeout),
      connection_(std::move(connection)),
      channel_(transport::OpenChannel(address_, connection_.tls)),
      stub_(v1::Admin::NewStub(channel_)) {}

void AdminClient::Prepare(grpc::ClientContext& context) const {
  context.set_deadline(std::chrono::system_clock::now() + timeout_);
  Authorize(context);
}

void AdminClient::PrepareAs(grpc::ClientContext& context,
                            const std::optional<std::string>& token) const {
  context.set_deadline(std::chrono::system_clock::now() + timeout_);
  if (token) transport::AddBearer(context, *token);
}

void AdminClient::Authorize(grpc::ClientContext& context) const {
  if (connection_.token) transport::AddBearer(context, *connection_.token);
}

Outcome AdminClient::Failed(std::string_view rpc, const grpc::Status& status) {
  const std::string start = "start it with `valet-server --listen " + address_ +
                            "`, or point valetctl at it with --server HOST:PORT";
  const bool connected = channel_->GetState(false) == GRPC_CHANNEL_READY;
  switch (status.error_code()) {
    case grpc::StatusCode::UNAVAILABLE:
      if (LooksLikeTls(status.error_message())) {
        const std::string fix =
            connection_.tls.enabled
                ? "the TLS handshake failed: check --tls-ca (the CA of the server's "
                  "certificate), --tls-cert/--tls-key (a client certificate the server's "
                  "--tls-ca signed) and --tls-server-name"
                : "if valet-server runs with --tls-cert, pass --tls-ca PEM (and --tls-cert/"
                  "--tls-key if it requires client certificates)";
        return Outcome::Unreachable("cannot talk to valet-server at " + address_ + " (" +
                                    status.error_message() + "); " + fix);
      }
      if (!connected || Lower(status.error_message()).find("connect") != std::string::npos) {
        return Outcome::Unreachable("cannot reach valet-server at " + address_ + " (" +
                                    ConnectCause(status.error_message()) +
                                    "); is it running? " + start);
      }
      // The server answered UNAVAILABLE itself: it is draining.
      return Outcome::Unreachable("valet-server at " + address_ + " is not serving (" +
                                  status.error_message() + "); wait until it is back, then retry");
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      if (!connected) {
        return Outcome::Unreachable("cannot reach valet-server at " + address_ + " within " +
                                    std::to_string(timeout_.count()) +
                                    " ms (no answer); is the address right? " + start);
      }
      return Outcome::Refused("valet-server at " + address_ + " did not finish " +
                              std::string(rpc) + " within " + std::to_string(timeout_.count()) +
                              " ms; retry with a longer --timeout");
    case grpc::StatusCode::UNAUTHENTICATED:
      return Outcome::Refused(
          std::string(rpc) + " refused by valet-server (UNAUTHENTICATED): " +
          status.error_message() +
          (connection_.token ? "; the token sent came from --token-file or $VALET_OPERATOR_TOKEN"
                             : "; pass the operator token with --token-file FILE (or set "
                               "VALET_OPERATOR_TOKEN)"));
    case grpc::StatusCode::UNIMPLEMENTED:
      return Outcome::Refused("valet-server at " + address_ + " does not implement " +
                              std::string(rpc) + ": " + status.error_message());
    default:
      return Outcome::Refused(std::string(rpc) + " refused by valet-server (" +
                              std::string(CodeName(status.error_code())) +
                              "): " + status.error_message());
  }
}

}  // namespace valet::ctl
