#include "server/rpc/access_policy.h"

#include <arpa/inet.h>
#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "common/caller_text.h"
#include "common/credential_files.h"
#include "server/rpc/convert.h"

namespace valet::rpc {
namespace {

constexpr std::size_t kMinTokenLength = 16;
constexpr std::string_view kHowToSend =
    "send metadata `authorization: Bearer TOKEN` (valetctl --token-file FILE or the "
    "VALET_OPERATOR_TOKEN variable; grpcurl -H 'authorization: Bearer TOKEN')";

// "HOST:PORT", "[V6]:PORT" or "V6:PORT" → HOST; the port is the bind's business.
std::string_view ListenHost(std::string_view listen) {
  if (!listen.empty() && listen.front() == '[') {
    const auto close = listen.find(']');
    return close == std::string_view::npos ? listen : listen.substr(1, close - 1);
  }
  const auto colon = listen.rfind(':');
  return colon == std::string_view::npos ? listen : listen.substr(0, colon);
}

bool LowerEquals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto lower = [](char c) { return c >= 'A' && c <= 'Z' ? static_cast<char>(c + 32) : c; };
    if (lower(a[i]) != lower(b[i])) return false;
  }
  return true;
}

std::array<std::uint8_t, 32> Sha256(std::string_view text) {
  std::array<std::uint8_t, 32> digest{};
  unsigned int size = 0;
  EVP_Digest(text.data(), text.size(), digest.data(), &size, EVP_sha256(), nullptr);
  return digest;
}

// The log's word for a refusal (never the token).
std::string_view VerdictName(OperatorVerdict verdict) {
  switch (verdict) {
    case OperatorVerdict::kAdmitted: return "admitted";
    case OperatorVerdict::kMissing: return "no_token";
    case OperatorVerdict::kMalformed: return "malformed";
    case OperatorVerdict::kRejected: return "unknown_token";
  }
  return "unknown";
}

std::string OctalMode(mode_t mode) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "%04o", static_cast<unsigned>(mode & 07777));
  return buf;
}

}  // namespace

bool IsLoopbackListen(std::string_view listen) {
  const std::string host(ListenHost(listen));
  if (LowerEquals(host, "localhost")) return true;
  in_addr v4{};
  if (inet_pton(AF_INET, host.c_str(), &v4) == 1) {
    return (ntohl(v4.s_addr) >> 24) == 127;  // 127.0.0.0/8
  }
  in6_addr v6{};
  if (inet_pton(AF_INET6, host.c_str(), &v6) == 1) {
    return std::memcmp(&v6, &in6addr_loopback, sizeof v6) == 0;
  }
  return false;
}

Status CheckServingSecurity(std::string_view listen, const SecurityConfig& s, bool tokens_given) {
  if (!s.tls_cert.empty() && s.tls_key.empty()) {
    return Status::InvalidArgument(
        "--tls-cert is given without --tls-key: TLS needs the certificate and its private key");
  }
  if (s.tls_cert.empty() && !s.tls_key.empty()) {
    return Status::InvalidArgument(
        "--tls-key is given without --tls-cert: TLS needs the certificate and its private key");
  }
  if (!s.tls_ca.empty() && s.tls_cert.empty()) {
    return Status::InvalidArgument(
        "--tls-ca (require client certificates) needs TLS itself: add --tls-cert PEM "
        "--tls-key PEM");
  }
  const bool loopback = IsLoopbackListen(listen);
  if (!s.tls() && !loopback) {
    return Status::InvalidArgument(
        "--listen " + std::string(listen) +
        " is not a loopback address, and without TLS valet-server serves only this machine: "
        "pass --tls-cert PEM --tls-key PEM (and --tls-ca PEM to require car certificates, "
        "--operator-tokens FILE for Admin), or listen on 127.0.0.1:PORT");
  }
  if (s.tls() && !loopback && !tokens_given) {
    return Status::InvalidArgument(
        "--listen " + std::string(listen) +
        " is reachable from the network and no --operator-tokens FILE is given: valet.v1.Admin "
        "would be open to anyone who can connect; add --operator-tokens FILE (one token a line)");
  }
  return Status::Ok();
}

Result<std::vector<std::string>> ParseOperatorTokens(std::string_view text,
                                                     std::string_view source) {
  std::vector<std::string> tokens;
  for (const auto& [line_no, line] : TokenLines(text)) {
    // The token itself is never echoed: the file may hold real secrets.
    if (!IsPrintableToken(line) || line.size() < kMinTokenLength) {
      return Status::InvalidArgument(std::string(source) + ":" + std::to_string(line_no) +
                                     ": an operator token must be at "
                                     "least " +
                                     std::to_string(kMinTokenLength) +
                                     " printable characters without spaces "
                                     "(make one with `openssl rand -hex 32`)");
    }
    tokens.emplace_back(line);
  }
  if (tokens.empty()) {
    return Status::InvalidArgument(std::string(source) +
                                   " holds no operator token (one a line; blank lines and "
                                   "# comments are skipped)");
  }
  return tokens;
}

Result<std::vector<std::string>> LoadOperatorTokens(const std::string& path) {
  struct stat st {};
  if (stat(path.c_str(), &st) != 0) {
    return Status::NotFound("cannot read the operator token file " + path + ": " +
                            std::strerror(errno));
  }
  if (!S_ISREG(st.st_mode)) {
    return Status::InvalidArgument("the operator token file " + path + " is not a regular file");
  }
  if ((st.st_mode & 077) != 0) {
    return Status::FailedPrecondition("the operator token file " + path +
                                      " may be read by group or others (mode " +
                                      OctalMode(st.st_mode) + "); run `chmod 600 " + path + "`");
  }
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  if (!in.good() && !in.eof()) {
    return Status::NotFound("cannot read the operator token file " + path);
  }
  return ParseOperatorTokens(text.str(), path);
}

OperatorTokens::OperatorTokens(const std::vector<std::string>& tokens) {
  for (const std::string& t : tokens) digests_.push_back(Sha256(t));
}

OperatorVerdict OperatorTokens::Check(const std::vector<std::string_view>& authorization) const {
  if (authorization.empty()) return OperatorVerdict::kMissing;
  if (authorization.size() > 1) return OperatorVerdict::kMalformed;
  const std::string_view value = TrimBlanks(authorization.front());
  constexpr std::string_view kScheme = "bearer";
  if (value.size() <= kScheme.size() || !LowerEquals(value.substr(0, kScheme.size()), kScheme) ||
      value[kScheme.size()] != ' ') {
    return OperatorVerdict::kMalformed;
  }
  const std::string_view token = TrimBlanks(value.substr(kScheme.size()));
  if (token.empty()) return OperatorVerdict::kMalformed;
  // Equal-size digests compared with every accepted one, no early exit:
  // the time taken says nothing about the token or which one matched.
  const auto presented = Sha256(token);
  int matched = 0;
  for (const auto& d : digests_) {
    matched |= CRYPTO_memcmp(d.data(), presented.data(), d.size()) == 0 ? 1 : 0;
  }
  return matched != 0 ? OperatorVerdict::kAdmitted : OperatorVerdict::kRejected;
}

Status OperatorRefusal(OperatorVerdict verdict, bool mtls) {
  switch (verdict) {
    case OperatorVerdict::kAdmitted:
      return Status::Ok();
    case OperatorVerdict::kMissing:
      return Status::Unauthenticated(
          "valet.v1.Admin needs an operator token and this call has none: " +
          std::string(kHowToSend) +
          (mtls ? "; a car's certificate alone does not authorise Admin calls" : ""));
    case OperatorVerdict::kMalformed:
      return Status::Unauthenticated(
          "the authorization metadata must be exactly one `Bearer TOKEN` value: " +
          std::string(kHowToSend));
    case OperatorVerdict::kRejected:
      break;
  }
  return Status::Unauthenticated(
      "the operator token is not accepted by this valet-server (it is not in the "
      "server's --operator-tokens file); check valetctl --token-file");
}

Status CheckCarIdentity(const std::optional<std::string>& certified, std::string_view car_id) {
  if (!certified) return Status::Ok();
  if (certified->empty()) {
    return Status::PermissionDenied(
        "the client certificate names no car (it has no common name); give each car a "
        "certificate with CN=<car id>");
  }
  if (*certified != car_id) {
    // Quoted, not echoed: a 64 KiB id whole in the message would exceed the
    // client's metadata limit, and gRPC would reset the connection under
    // every other stream on it.
    return Status::PermissionDenied("certificate names car " + QuoteForMessage(*certified) +
                                    "; this call is for car " + QuoteForMessage(car_id));
  }
  return Status::Ok();
}

std::string DescribeSecurity(std::string_view listen, const SecurityConfig& s) {
  const std::string admin = s.operator_tokens.empty()
                                ? "open"
                                : "token (" + std::to_string(s.operator_tokens.size()) + " from " +
                                      s.operator_tokens_file + ")";
  if (!s.tls()) {
    return "event=security transport=plaintext reach=loopback-only listen=" + std::string(listen) +
           " cars=unauthenticated admin=" + admin +
           " note=\"without --tls-cert/--tls-key valet-server serves this machine only\"";
  }
  return std::string("event=security transport=") + (s.mtls() ? "mtls" : "tls") +
         " reach=" + (IsLoopbackListen(listen) ? "loopback-only" : "network") +
         " listen=" + std::string(listen) + " cert=" + s.tls_cert +
         (s.mtls() ? " client_ca=" + s.tls_ca + " cars=certificate-cn"
                   : std::string(" cars=unauthenticated")) +
         " admin=" + admin;
}

AccessPolicy::AccessPolicy(const SecurityConfig& security)
    : mtls_(security.mtls()), tokens_(security.operator_tokens) {}

std::optional<std::string> AccessPolicy::CertifiedCar(const grpc::ServerContextBase& context) const {
  if (!mtls_) return std::nullopt;
  const auto auth = context.auth_context();
  if (!auth) return std::string();
  const auto names = auth->FindPropertyValues(GRPC_X509_CN_PROPERTY_NAME);
  if (names.empty()) return std::string();
  return std::string(names.front().data(), names.front().size());
}

grpc::Status AccessPolicy::AdmitCar(const grpc::ServerContextBase& context,
                                    std::string_view car_id) const {
  if (!mtls_) return grpc::Status::OK;
  const Status checked = CheckCarIdentity(CertifiedCar(context), car_id);
  if (checked.ok()) return grpc::Status::OK;
  spdlog::warn("event=car_refused peer={} why=\"{}\"", context.peer(), checked.message());
  return ToGrpc(checked);
}

grpc::Status AccessPolicy::AdmitOperator(const grpc::ServerContextBase& context,
                                         std::string_view rpc) const {
  if (!tokens_.enabled()) return grpc::Status::OK;
  std::vector<std::string_view> values;
  const auto [from, to] = context.client_metadata().equal_range("authorization");
  for (auto it = from; it != to; ++it) values.emplace_back(it->second.data(), it->second.size());
  const OperatorVerdict verdict = tokens_.Check(values);
  if (verdict == OperatorVerdict::kAdmitted) return grpc::Status::OK;
  spdlog::warn("event=admin_refused rpc={} peer={} why={}", rpc, context.peer(),
               VerdictName(verdict));
  return ToGrpc(OperatorRefusal(verdict, mtls_));
}

}  // namespace valet::rpc
