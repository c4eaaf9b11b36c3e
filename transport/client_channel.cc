#include "transport/client_channel.h"

#include <arpa/inet.h>
#include <netdb.h>
#include <sys/socket.h>

#include <sstream>
#include <vector>

#include "common/credential_files.h"

namespace valet::transport {
namespace {

// "10.0.0.1:50051,10.0.0.2:50051" -> "ipv4:10.0.0.1:50051,10.0.0.2:50051".
// Host names are resolved once, here (IPv4). Empty when nothing resolves.
std::string ListTarget(const std::string& list, std::string* first_host) {
  std::vector<std::string> resolved;
  std::stringstream in(list);
  std::string entry;
  while (std::getline(in, entry, ',')) {
    const auto colon = entry.rfind(':');
    if (entry.empty() || colon == std::string::npos) continue;
    const std::string host = entry.substr(0, colon);
    const std::string port = entry.substr(colon + 1);
    if (first_host->empty()) *first_host = host;
    addrinfo hints{};
    hints.ai_family = AF_INET;
    hints.ai_socktype = SOCK_STREAM;
    addrinfo* found = nullptr;
    if (getaddrinfo(host.c_str(), port.c_str(), &hints, &found) != 0 || found == nullptr) continue;
    char text[INET_ADDRSTRLEN] = {};
    const auto* in4 = reinterpret_cast<const sockaddr_in*>(found->ai_addr);
    if (inet_ntop(AF_INET, &in4->sin_addr, text, sizeof text) != nullptr) {
      resolved.push_back(std::string(text) + ":" + port);
    }
    freeaddrinfo(found);
  }
  if (resolved.empty()) return "";
  std::string target = "ipv4:";
  for (std::size_t i = 0; i < resolved.size(); ++i) target += (i ? "," : "") + resolved[i];
  return target;
}

}  // namespace

Result<ClientTlsPem> LoadClientTls(const ClientTls& tls) {
  if (!tls.cert.empty() && tls.key.empty()) {
    return Status::InvalidArgument(
        "--tls-cert is given without --tls-key: a client certificate needs its private key");
  }
  if (tls.cert.empty() && !tls.key.empty()) {
    return Status::InvalidArgument(
        "--tls-key is given without --tls-cert: a client certificate needs both");
  }
  ClientTlsPem pem;
  pem.enabled = tls.enabled();
  if (!pem.enabled) {
    if (!tls.server_name.empty()) {
      return Status::InvalidArgument(
          "--tls-server-name needs TLS: add --tls-ca PEM (the CA that signed the server's "
          "certificate)");
    }
    return pem;
  }
  pem.server_name = tls.server_name;
  if (!tls.ca.empty()) {
    auto ca = ReadPemFile("--tls-ca", tls.ca);
    if (!ca.ok()) return ca.status();
    pem.ca = *ca;
  }
  if (!tls.cert.empty()) {
    auto cert = ReadPemFile("--tls-cert", tls.cert);
    if (!cert.ok()) return cert.status();
    auto key = ReadPemFile("--tls-key", tls.key);
    if (!key.ok()) return key.status();
    pem.cert = *cert;
    pem.key = *key;
  }
  return pem;
}

std::shared_ptr<grpc::ChannelCredentials> MakeChannelCredentials(const ClientTlsPem& pem) {
  if (!pem.enabled) return grpc::InsecureChannelCredentials();
  grpc::SslCredentialsOptions options;
  options.pem_root_certs = pem.ca;  // empty: the system's roots
  options.pem_cert_chain = pem.cert;
  options.pem_private_key = pem.key;
  return grpc::SslCredentials(options);
}

std::shared_ptr<grpc::Channel> OpenChannel(const std::string& address, const ClientTlsPem& pem,
                                           grpc::ChannelArguments args) {
  if (!pem.server_name.empty()) args.SetSslTargetNameOverride(pem.server_name);
  if (address.find(',') == std::string::npos) {
    return grpc::CreateCustomChannel(address, MakeChannelCredentials(pem), args);
  }
  // Several servers on one PostgreSQL database, one active
  // (docs/operating.md, "High availability"): every address is connected,
  // and gRPC's client-side health checking sends calls only to the one whose
  // valet.v1.Fleet is SERVING; standbys answer NOT_SERVING. When the active
  // changes, calls follow within a health update and a reconnect.
  std::string first_host;
  const std::string target = ListTarget(address, &first_host);
  if (pem.enabled && pem.server_name.empty() && !first_host.empty()) {
    args.SetSslTargetNameOverride(first_host);  // the certificate names the host, not the IP
  }
  args.SetServiceConfigJSON(
      R"({"loadBalancingConfig":[{"round_robin":{}}],)"
      R"("healthCheckConfig":{"serviceName":"valet.v1.Fleet"}})");
  args.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, 100);
  args.SetInt(GRPC_ARG_MIN_RECONNECT_BACKOFF_MS, 100);
  args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, 1000);
  return grpc::CreateCustomChannel(target.empty() ? address : target, MakeChannelCredentials(pem),
                                   args);
}

Result<std::shared_ptr<grpc::Channel>> OpenChannel(const std::string& address, const ClientTls& tls,
                                                   grpc::ChannelArguments args) {
  auto pem = LoadClientTls(tls);
  if (!pem.ok()) return pem.status();
  return OpenChannel(address, *pem, std::move(args));
}

}  // namespace valet::transport
