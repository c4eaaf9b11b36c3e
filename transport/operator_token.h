// The operator's token on the client side: read from a file (valetctl
// --token-file) or the VALET_OPERATOR_TOKEN variable, and sent as
// `authorization: Bearer TOKEN` metadata on each call. The metadata is put
// on the ClientContext directly, not through call credentials, which gRPC
// refuses to send over a plaintext channel (valet-server on loopback may
// still require a token).
#ifndef VALET_TRANSPORT_OPERATOR_TOKEN_H_
#define VALET_TRANSPORT_OPERATOR_TOKEN_H_

#include <grpcpp/grpcpp.h>

#include <optional>
#include <string>
#include <string_view>

#include "common/status.h"

namespace valet::transport {

inline constexpr std::string_view kTokenVariable = "VALET_OPERATOR_TOKEN";

// The one token of a token file's text: blank lines and `#` comments are
// skipped, surrounding blanks trimmed. INVALID_ARGUMENT (naming `source`)
// when there is none, more than one, or it has spaces or control characters.
Result<std::string> ParseOperatorToken(std::string_view text, std::string_view source);

// Reads a token file; refused when group or others may read it (the message
// says `chmod 600 FILE`), as ssh refuses a private key.
Result<std::string> ReadOperatorToken(const std::string& path);

// --token-file wins over $VALET_OPERATOR_TOKEN; nullopt when neither is set.
// `env_value`: the variable's value, or nullptr when unset.
Result<std::optional<std::string>> ChooseOperatorToken(const std::string& token_file,
                                                       const char* env_value);

// Adds `authorization: Bearer TOKEN` to the call.
void AddBearer(grpc::ClientContext& context, const std::string& token);

}  // namespace valet::transport

#endif  // VALET_TRANSPORT_OPERATOR_TOKEN_H_
