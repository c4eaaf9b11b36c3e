// Who may call what: the server's transport security as seen by a handler.
//
// Two kinds of caller, kept apart:
//   - cars call valet.v1.Fleet. With mTLS (--tls-ca) a car's identity is its
//     client certificate's common name, and every Fleet call must be for
//     that car. An operator token on a Fleet call counts for nothing.
//   - operators call valet.v1.Admin. With --operator-tokens every Admin call
//     needs `authorization: Bearer TOKEN` naming an accepted token; a car's
//     certificate alone gets UNAUTHENTICATED. A car reads the lot's map
//     with Fleet.GetMap, which names no holder.
// Health and reflection are other services and stay open.
//
// The pure parts (token file, bearer header, identity, listen address) are
// free functions so they are tested without a server; AccessPolicy binds
// them to a call's grpc::ServerContext.
#ifndef VALET_SERVER_RPC_ACCESS_POLICY_H_
#define VALET_SERVER_RPC_ACCESS_POLICY_H_

#include <grpcpp/grpcpp.h>

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/status.h"

namespace valet::rpc {

// What valet-server was told about transport security (flags of the same
// names; empty strings are "not given").
struct SecurityConfig {
  std::string tls_cert;              // PEM file: the server's certificate chain
  std::string tls_key;               // PEM file: its private key
  std::string tls_ca;                // PEM file: CA that signs car/operator certificates (mTLS)
  std::string operator_tokens_file;  // where the tokens came from (for messages only)
  std::vector<std::string> operator_tokens;  // accepted Admin tokens; empty: Admin is open

  bool tls() const { return !tls_cert.empty(); }
  bool mtls() const { return tls() && !tls_ca.empty(); }
};

// ---- pure functions --------------------------------------------------------

// True for an address that only this machine can reach: 127.0.0.0/8,
// localhost, ::1 / [::1], each with a :PORT.
bool IsLoopbackListen(std::string_view listen);

// Flag combinations valet-server refuses to start with (the caller exits 2):
// a cert without a key or the reverse, --tls-ca without --tls-cert, a
// non-loopback address without TLS, or with TLS but no operator tokens.
// The message names the flags to add. `tokens_given`: --operator-tokens set.
Status CheckServingSecurity(std::string_view listen, const SecurityConfig& security,
                            bool tokens_given);

// The accepted tokens of a token file's text: one per line, surrounding
// blanks trimmed, blank lines and `#` comments skipped. A token is at least
// 16 characters of printable ASCII without spaces (it travels in an HTTP/2
// header). INVALID_ARGUMENT naming `source` and the line for a bad token or
// a file without any.
Result<std::vector<std::string>> ParseOperatorTokens(std::string_view text,
                                                     std::string_view source);

// Reads and parses a token file. Refused (FAILED_PRECONDITION) when group or
// others may read it, as ssh refuses a private key: the message says
// `chmod 600 FILE`. NOT_FOUND / INVALID_ARGUMENT name the file.
Result<std::vector<std::string>> LoadOperatorTokens(const std::string& path);

// How an Admin call's credentials fare against the accepted tokens.
enum class OperatorVerdict {
  kAdmitted,
  kMissing,    // no authorization metadata
  kMalformed,  // not `Bearer TOKEN`, or more than one authorization value
  kRejected,   // a bearer token that is not accepted
};

// SHA-256 of each accepted token; a presented token is hashed and compared
// with every one in constant time, so neither timing nor a log shows a token.
class OperatorTokens {
 public:
  OperatorTokens() = default;
  explicit OperatorTokens(const std::vector<std::string>& tokens);

  bool enabled() const { return !digests_.empty(); }
  // `authorization`: every value of the call's authorization metadata.
  OperatorVerdict Check(const std::vector<std::string_view>& authorization) const;

 private:
  std::vector<std::array<std::uint8_t, 32>> digests_;
};

// UNAUTHENTICATED saying what is missing or wrong and how to send a token
// (never the token), or OK for kAdmitted. `mtls`: add that a car's
// certificate alone does not authorise Admin calls.
Status OperatorRefusal(OperatorVerdict verdict, bool mtls);

// With mTLS a car's certificate names it: `car_id` must be that name.
// `certified`: the certificate's car id; nullopt when mTLS is off (no check).
// PERMISSION_DENIED "certificate names car 'X'; this call is for car 'Y'",
// each name as QuoteForMessage gives it (a huge one by its head and length).
Status CheckCarIdentity(const std::optional<std::string>& certified, std::string_view car_id);

// The one line valet-server logs at start about its security.
std::string DescribeSecurity(std::string_view listen, const SecurityConfig& security);

// ---- bound to calls --------------------------------------------------------

class AccessPolicy {
 public:
  AccessPolicy() = default;  // plaintext, Admin open (the in-process default)
  explicit AccessPolicy(const SecurityConfig& security);

  bool mtls() const { return mtls_; }
  bool tokens() const { return tokens_.enabled(); }

  // The car the peer's certificate names (its common name), or nullopt when
  // mTLS is off. Under mTLS a certificate without a common name yields "".
  std::optional<std::string> CertifiedCar(const grpc::ServerContextBase& context) const;

  // OK, or PERMISSION_DENIED when the call's certificate names another car.
  grpc::Status AdmitCar(const grpc::ServerContextBase& context, std::string_view car_id) const;

  // OK, or UNAUTHENTICATED saying what is missing or wrong and how to send
  // it. `rpc` names the method in the log line (never the token).
  grpc::Status AdmitOperator(const grpc::ServerContextBase& context, std::string_view rpc) const;

 private:
  bool mtls_ = false;
  OperatorTokens tokens_;
};

}  // namespace valet::rpc

#endif  // VALET_SERVER_RPC_ACCESS_POLICY_H_
