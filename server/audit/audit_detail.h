// Reading what a row's detail says. Detail is "key=value" words for people;
// the replay and valetctl read a few of them back. Rows written before the
// path column (migration 0006) carry their path only there.
#ifndef VALET_SERVER_AUDIT_AUDIT_DETAIL_H_
#define VALET_SERVER_AUDIT_AUDIT_DETAIL_H_

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "server/domain/records.h"

namespace valet {

// Where `key` ("claims=") starts a word of `detail` ("path=" is not in
// "xpath="), or npos.
std::size_t KeyAt(const std::string& detail, std::string_view key);

// The vertex list after `key` ("requeue=", "in_doubt="); nullopt when the
// key is missing or its value is not a list of vertex ids.
std::optional<std::vector<VertexId>> ListIn(const std::string& detail, std::string_view key);

// The row's path: its path column or, for a row from before that column,
// the "path=" of its detail. nullopt when it has neither.
std::optional<std::vector<VertexId>> PathOf(const AuditRecord& row);

}  // namespace valet

#endif  // VALET_SERVER_AUDIT_AUDIT_DETAIL_H_
