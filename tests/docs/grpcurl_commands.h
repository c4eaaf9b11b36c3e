// The grpcurl commands a Markdown page shows, read the way a shell would pass
// them to grpcurl: code lines only (fenced or indented four spaces), an
// optional `$ ` prompt, backslash continuations joined, quotes removed,
// comments and pipes cut off.
#ifndef VALET_TESTS_DOCS_GRPCURL_COMMANDS_H_
#define VALET_TESTS_DOCS_GRPCURL_COMMANDS_H_

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/status.h"

namespace valet::testing {

// What a `$(...)` command substitution stands for: the docs use one to
// compute a time in milliseconds, and any number will do for parsing.
inline constexpr std::string_view kSubstitutedValue = "0";

struct GrpcurlCommand {
  std::string where;  // "docs/operating.md:32"
  std::string text;   // the command as written, continuations joined
  std::vector<std::string> words;  // after the shell: "grpcurl", "-plaintext", ...
};

// Every grpcurl command in `markdown`; `name` prefixes each `where`.
std::vector<GrpcurlCommand> FindGrpcurlCommands(std::string_view name, std::string_view markdown);

// The words of one shell command line; stops at an unquoted `#` comment or
// a `|`, `;`, `&`, `>`. INVALID_ARGUMENT for an unterminated quote.
Result<std::vector<std::string>> ShellWords(std::string_view line);

// What one grpcurl call asks for: `list [SYMBOL]`, `describe SYMBOL`, or a
// call of `method` ("pkg.Service/Method") with an optional `-d` body.
struct GrpcurlCall {
  std::string verb;    // "list", "describe" or "call"
  std::string symbol;  // list/describe's symbol (may be empty for list)
  std::string service;
  std::string method;
  std::optional<std::string> data;  // -d
};

// INVALID_ARGUMENT naming the word when a flag is not one grpcurl has (so
// a flag that takes a value is never mistaken for the address) or the
// positional arguments do not fit.
Result<GrpcurlCall> ParseGrpcurl(const std::vector<std::string>& words);

}  // namespace valet::testing

#endif  // VALET_TESTS_DOCS_GRPCURL_COMMANDS_H_
