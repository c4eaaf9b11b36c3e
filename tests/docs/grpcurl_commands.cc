#include "tests/docs/grpcurl_commands.h"

#include <set>

namespace valet::testing {
namespace {

std::string_view TrimLeft(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  return s;
}

bool IsIndentedCode(std::string_view line) { return line.substr(0, 4) == "    "; }

// The end of a `$(...)` starting at `open` (the index of '('), nested
// parentheses and quotes included; npos when it never closes.
std::size_t SubstitutionEnd(std::string_view s, std::size_t open) {
  int depth = 0;
  char quote = 0;
  for (std::size_t i = open; i < s.size(); ++i) {
    const char c = s[i];
    if (quote != 0) {
      if (c == quote) quote = 0;
      continue;
    }
    if (c == '\'' || c == '"') quote = c;
    if (c == '(') ++depth;
    if (c == ')' && --depth == 0) return i;
  }
  return std::string_view::npos;
}

}  // namespace

std::vector<GrpcurlCommand> FindGrpcurlCommands(std::string_view name, std::string_view markdown) {
  std::vector<GrpcurlCommand> found;
  bool fenced = false;
  int number = 0;
  std::size_t pos = 0;
  while (pos <= markdown.size()) {
    std::size_t end = markdown.find('\n', pos);
    if (end == std::string_view::npos) end = markdown.size();
    std::string_view line = markdown.substr(pos, end - pos);
    pos = end + 1;
    ++number;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (TrimLeft(line).substr(0, 3) == "```") {
      fenced = !fenced;
      continue;
    }
    if (!fenced && !IsIndentedCode(line)) continue;
    std::string_view code = TrimLeft(line);
    if (code.substr(0, 2) == "$ ") code.remove_prefix(2);
    if (code.substr(0, 8) != "grpcurl ") continue;
    GrpcurlCommand command;
    command.where = std::string(name) + ":" + std::to_string(number);
    command.text = std::string(code);
    // A trailing backslash continues the command on the next line.
    while (!command.text.empty() && command.text.back() == '\\' && pos < markdown.size()) {
      command.text.pop_back();
      end = markdown.find('\n', pos);
      if (end == std::string_view::npos) end = markdown.size();
      std::string_view next = markdown.substr(pos, end - pos);
      if (!next.empty() && next.back() == '\r') next.remove_suffix(1);
      pos = end + 1;
      ++number;
      command.text += " ";
      command.text += TrimLeft(next);
    }
    found.push_back(std::move(command));
  }
  return found;
}

Result<std::vector<std::string>> ShellWords(std::string_view s) {
  std::vector<std::string> words;
  std::string word;
  bool in_word = false;
  auto finish = [&] {
    if (in_word) words.push_back(word);
    word.clear();
    in_word = false;
  };
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (c == ' ' || c == '\t') {
      finish();
      continue;
    }
    if (!in_word && c == '#') break;  // a comment
    if (c == '|' || c == ';' || c == '&' || c == '>') break;  // the command ends
    in_word = true;
    if (c == '\\' && i + 1 < s.size()) {
      word += s[++i];
    } else if (c == '\'') {
      const std::size_t close = s.find('\'', i + 1);
      if (close == std::string_view::npos) {
        return Status::InvalidArgument("unterminated ' in: " + std::string(s));
      }
      word += s.substr(i + 1, close - i - 1);
      i = close;
    } else if (c == '"') {
      std::size_t j = i + 1;
      for (; j < s.size() && s[j] != '"'; ++j) {
        if (s[j] == '\\' && j + 1 < s.size() &&
            (s[j + 1] == '"' || s[j + 1] == '\\' || s[j + 1] == '$')) {
          word += s[++j];
        } else if (s[j] == '$' && j + 1 < s.size() && s[j + 1] == '(') {
          const std::size_t close = SubstitutionEnd(s, j + 1);
          if (close == std::string_view::npos) {
            return Status::InvalidArgument("unterminated $( in: " + std::string(s));
          }
          word += kSubstitutedValue;
          j = close;
        } else {
          word += s[j];
        }
      }
      if (j >= s.size()) return Status::InvalidArgument("unterminated \" in: " + std::string(s));
      i = j;
    } else if (c == '$' && i + 1 < s.size() && s[i + 1] == '(') {
      const std::size_t close = SubstitutionEnd(s, i + 1);
      if (close == std::string_view::npos) {
        return Status::InvalidArgument("unterminated $( in: " + std::string(s));
      }
      word += kSubstitutedValue;
      i = close;
    } else {
      word += c;
    }
  }
  finish();
  return words;
}

Result<GrpcurlCall> ParseGrpcurl(const std::vector<std::string>& words) {
  // grpcurl's flags (grpcurl -help, v1.8): those that take a value, and the
  // switches. Accepting only these keeps `-x value` from being read as the
  // address and the method.
  static const std::set<std::string> kWithValue = {
      "-d", "-H", "-cacert", "-cert", "-key", "-servername", "-authority", "-connect-timeout",
      "-keepalive-time", "-max-time", "-max-msg-sz", "-format", "-import-path", "-proto",
      "-protoset", "-protoset-out", "-rpc-header", "-reflect-header", "-user-agent",
      "-alts-handshaker-service", "-alts-target-service-account"};
  static const std::set<std::string> kSwitches = {
      "-plaintext", "-insecure", "-v", "-vv", "-emit-defaults", "-allow-unknown-fields",
      "-format-error", "-msg-template", "-alts", "-unix", "-expand-headers",
      "-use-reflection", "-help", "-version"};
  if (words.empty() || words.front() != "grpcurl") {
    return Status::InvalidArgument("not a grpcurl command");
  }
  GrpcurlCall call;
  std::vector<std::string> positional;
  for (std::size_t i = 1; i < words.size(); ++i) {
    const std::string& w = words[i];
    if (w.size() > 1 && w.front() == '-') {
      const std::string flag = w.substr(0, w.find('='));
      if (kWithValue.count(flag) != 0) {
        std::string value;
        if (flag.size() < w.size()) {
          value = w.substr(flag.size() + 1);
        } else if (i + 1 < words.size()) {
          value = words[++i];
        } else {
          return Status::InvalidArgument("grpcurl flag " + flag + " needs a value");
        }
        if (flag == "-d") call.data = value;
        continue;
      }
      if (kSwitches.count(flag) != 0) continue;
      return Status::InvalidArgument("not a grpcurl flag this test knows: " + w +
                                     " (add it to tests/docs/grpcurl_commands.cc)");
    }
    positional.push_back(w);
  }
  if (positional.size() < 2) {
    return Status::InvalidArgument("expected ADDRESS and list, describe or SERVICE/METHOD");
  }
  const std::string& verb = positional[1];
  if (verb == "list" || verb == "describe") {
    if (positional.size() > 3) return Status::InvalidArgument(verb + " takes one symbol");
    call.verb = verb;
    if (positional.size() == 3) call.symbol = positional[2];
    if (verb == "describe" && call.symbol.empty()) {
      return Status::InvalidArgument("describe without a symbol lists everything: name one");
    }
    return call;
  }
  if (positional.size() != 2) {
    return Status::InvalidArgument("extra arguments after " + verb);
  }
  // grpcurl accepts pkg.Service/Method and pkg.Service.Method.
  std::size_t cut = verb.rfind('/');
  if (cut == std::string::npos) cut = verb.rfind('.');
  if (cut == std::string::npos || cut == 0 || cut + 1 == verb.size()) {
    return Status::InvalidArgument("\"" + verb + "\" is not SERVICE/METHOD");
  }
  call.verb = "call";
  call.service = verb.substr(0, cut);
  call.method = verb.substr(cut + 1);
  return call;
}

}  // namespace valet::testing
