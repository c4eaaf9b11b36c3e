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

// The flags with their files read: what a channel's credentials are made of.
struct ClientTlsPem {
  bool enabled = false;       // false: plaintext
  std::string ca, cert, key;  // PEM text; empty when not given
  std::string server_name;
};

// Checks the flags and reads the PEM files, touching no gRPC state (so a
// caller may still block signals before gRPC starts its threads).
// INVALID_ARGUMENT for --tls-cert without --tls-key (or the reverse),
// --tls-server-name without TLS, or a file that cannot be read or holds no
// PEM block; the message names the flag and the file.
Result<ClientTlsPem> LoadClientTls(const ClientTls& tls);

// Plaintext or TLS credentials, and the channel arguments that go with them
// (the server-name override), from loaded flags.
std::shared_ptr<grpc::ChannelCredentials> MakeChannelCredentials(const ClientTlsPem& pem);
std::shared_ptr<grpc::Channel> OpenChannel(const std::string& address, const ClientTlsPem& pem,
                                           grpc::ChannelArguments args = {});

// LoadClientTls, then a channel to `address` with those credentials.
// `address` may list several servers, "HOST:PORT,HOST:PORT,…" (standbys
// and the active of one PostgreSQL database): calls then go to whichever
// reports valet.v1.Fleet SERVING on grpc.health.v1.Health.
Result<std::shared_ptr<grpc::Channel>> OpenChannel(const std::string& address, const ClientTls& tls,
                                                   grpc::ChannelArguments args = {});

}  // namespace valet::transport

#endif  // VALET_TRANSPORT_CLIENT_CHANNEL_H_
