// A client's channel to valet-server, plaintext or TLS, from the flags
// valet-car and valetctl share: --tls-ca, --tls-cert, --tls-key,
// --tls-server-name. Errors name the flag and the file to fix.
#ifndef VALET_TRANSPORT_CLIENT_CHANNEL_H_
#define VALET_TRANSPORT_CLIENT_CHANNEL_H_

#include <grpcpp/grpcpp.h>

#include <memory>
#include <string>

#include "common/status.h"

namespace valet::transport {

struct ClientTls {
  // PEM CA that signed the server's certificate. Empty with TLS on: the
  // system's roots.
  std::string ca;
  // PEM client certificate and its key, for a server that requires them
  // (valet-server --tls-ca). A car's certificate's common name is its car id.
  std::string cert;
  std::string key;
  // The name checked in the server's certificate; empty: the host of the
  // address dialled (an IP address is checked against the IP SANs).
  std::string server_name;

  // TLS is on with --tls-ca or --tls-cert; otherwise the channel is plaintext.
  bool enabled() const { return !ca.empty() || !cert.empty(); }
};

// Reads the PEM files. INVALID_ARGUMENT for --tls-cert without --tls-key (or
// the reverse), --tls-server-name without TLS, or a file that cannot be read
// or holds no PEM block.
Result<std::shared_ptr<grpc::ChannelCredentials>> MakeChannelCredentials(const ClientTls& tls);

// A channel to `address` with those credentials; `args` may carry more
// channel arguments (the server-name override is added here).
Result<std::shared_ptr<grpc::Channel>> OpenChannel(const std::string& address, const ClientTls& tls,
                                                   grpc::ChannelArguments args = {});

}  // namespace valet::transport

#endif  // VALET_TRANSPORT_CLIENT_CHANNEL_H_
