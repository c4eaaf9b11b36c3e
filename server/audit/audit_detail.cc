#include "server/audit/audit_detail.h"

namespace valet {

std::size_t KeyAt(const std::string& detail, std::string_view key) {
  std::size_t at = detail.find(key);
  while (at != std::string::npos && at > 0 && detail[at - 1] != ' ') at = detail.find(key, at + 1);
  return at;
}

std::optional<std::vector<VertexId>> ListIn(const std::string& detail, std::string_view key) {
  const std::size_t at = KeyAt(detail, key);
  if (at == std::string::npos) return std::nullopt;
  const std::size_t from = at + key.size();
  const std::size_t end = detail.find(' ', from);
  return ParsePath(std::string_view(detail).substr(
      from, end == std::string::npos ? std::string::npos : end - from));
}

std::optional<std::vector<VertexId>> PathOf(const AuditRecord& row) {
  if (!row.path.empty()) return row.path;
  return ListIn(row.detail, "path=");
}

}  // namespace valet
