#include "server/domain/records.h"

#include <charconv>

namespace valet {
namespace {

template <typename Enum, std::size_t N>
std::optional<Enum> ParseName(std::string_view name, const std::string_view (&names)[N]) {
  for (std::size_t i = 0; i < N; ++i) {
    if (names[i] == name) return static_cast<Enum>(i);
  }
  return std::nullopt;
}

constexpr std::string_view kHoldKinds[] = {"reserved", "occupied", "quarantined", "blocked"};
constexpr std::string_view kGrantStates[] = {"active", "done", "revoked"};
constexpr std::string_view kRequestStates[] = {"waiting", "granted", "withdrawn"};

}  // namespace

std::string_view HoldKindName(HoldKind kind) { return kHoldKinds[static_cast<int>(kind)]; }
std::optional<HoldKind> ParseHoldKind(std::string_view name) {
  return ParseName<HoldKind>(name, kHoldKinds);
}
std::string_view GrantStateName(GrantState state) { return kGrantStates[static_cast<int>(state)]; }
std::string_view RequestStateName(RequestState state) {
  return kRequestStates[static_cast<int>(state)];
}

std::string FormatPath(const std::vector<VertexId>& path) {
  std::string out;
  for (std::size_t i = 0; i < path.size(); ++i) {
    if (i > 0) out += ',';
    out += std::to_string(path[i]);
  }
  return out;
}

std::optional<std::vector<VertexId>> ParsePath(std::string_view text) {
  std::vector<VertexId> path;
  if (text.empty()) return path;
  while (true) {
    const std::size_t comma = text.find(',');
    std::string_view field = text.substr(0, comma);
    VertexId id = 0;
    auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), id);
    if (ec != std::errc() || end != field.data() + field.size() || field.empty()) {
      return std::nullopt;
    }
    path.push_back(id);
    if (comma == std::string_view::npos) break;
    text.remove_prefix(comma + 1);
  }
  return path;
}

}  // namespace valet
