#include "transport/operator_token.h"

#include <sys/stat.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "common/credential_files.h"

namespace valet::transport {

Result<std::string> ParseOperatorToken(std::string_view text, std::string_view source) {
  std::optional<std::string> token;
  for (const auto& [line_no, line] : TokenLines(text)) {
    // Never echo the token: the message may end up in a terminal log.
    if (!IsPrintableToken(line)) {
      return Status::InvalidArgument(std::string(source) + ":" + std::to_string(line_no) +
                                     ": the token has spaces or control characters");
    }
    if (token) {
      return Status::InvalidArgument(std::string(source) + ":" + std::to_string(line_no) +
                                     ": a second token; the file must hold exactly one");
    }
    token = std::string(line);
  }
  if (!token) {
    return Status::InvalidArgument(std::string(source) +
                                   " holds no token (blank lines and # comments are skipped)");
  }
  return *token;
}

Result<std::string> ReadOperatorToken(const std::string& path) {
  struct stat st {};
  if (stat(path.c_str(), &st) != 0) {
    return Status::InvalidArgument("--token-file " + path + ": " + std::strerror(errno));
  }
  if ((st.st_mode & 077) != 0) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    return Status::InvalidArgument("--token-file " + path +
                                   " may be read by group or others "
                                   "(mode " +
                                   mode + "); run `chmod 600 " + path + "`");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::InvalidArgument("--token-file " + path + ": cannot read the file");
  std::stringstream text;
  text << in.rdbuf();
  return ParseOperatorToken(text.str(), "--token-file " + path);
}

Result<std::optional<std::string>> ChooseOperatorToken(const std::string& token_file,
                                                       const char* env_value) {
  if (!token_file.empty()) {
    auto token = ReadOperatorToken(token_file);
    if (!token.ok()) return token.status();
    return std::optional<std::string>(std::move(token).value());
  }
  if (env_value == nullptr || TrimBlanks(env_value).empty()) return std::optional<std::string>();
  auto token = ParseOperatorToken(env_value, kTokenVariable);
  if (!token.ok()) return token.status();
  return std::optional<std::string>(std::move(token).value());
}

void AddBearer(grpc::ClientContext& context, const std::string& token) {
  context.AddMetadata("authorization", "Bearer " + token);
}

}  // namespace valet::transport
