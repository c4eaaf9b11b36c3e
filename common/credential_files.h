// The text of the files that carry credentials, read the same way by
// valet-server and its clients: PEM certificates and keys, and token files
// (one token a line). What a file must hold beyond that (how many tokens,
// how long) is the caller's rule.
#ifndef VALET_COMMON_CREDENTIAL_FILES_H_
#define VALET_COMMON_CREDENTIAL_FILES_H_

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "common/status.h"

namespace valet {

// The whole file named by the flag `flag`. INVALID_ARGUMENT "FLAG PATH: ..."
// when it cannot be read or has no "-----BEGIN " line (a DER file, a path to
// the wrong file), so the message says which flag to fix.
Result<std::string> ReadPemFile(const std::string& flag, const std::string& path);

// A token file's lines that count: surrounding blanks (and a CR) trimmed,
// blank lines and `#` comments skipped, each with its 1-based line number
// for messages (the token itself must never be echoed).
struct TokenLine {
  std::size_t number;
  std::string_view text;
};
std::vector<TokenLine> TokenLines(std::string_view text);

// `s` without leading and trailing spaces, tabs, CRs and LFs (a token typed
// into a file, a variable or a header).
std::string_view TrimBlanks(std::string_view s);

// No character is a blank, a control character or beyond ASCII.
bool IsPrintableToken(std::string_view token);

}  // namespace valet

#endif  // VALET_COMMON_CREDENTIAL_FILES_H_
