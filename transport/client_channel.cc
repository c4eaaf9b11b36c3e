#include "transport/client_channel.h"

#include "common/credential_files.h"

namespace valet::transport {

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
  return grpc::CreateCustomChannel(address, MakeChannelCredentials(pem), args);
}

Result<std::shared_ptr<grpc::Channel>> OpenChannel(const std::string& address, const ClientTls& tls,
                                                   grpc::ChannelArguments args) {
  auto pem = LoadClientTls(tls);
  if (!pem.ok()) return pem.status();
  return OpenChannel(address, *pem, std::move(args));
}

}  // namespace valet::transport
