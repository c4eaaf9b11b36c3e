// The lot as a live valet-server tells it, now (GetLot, ListVertices,
// ListCars, ListGrants) or as its audit log says it was at a moment
// (QueryAudit replayed from the first row): what `render` and the
// dashboard's map draw.
#ifndef VALET_TOOLS_VALETCTL_SERVER_SCENE_H_
#define VALET_TOOLS_VALETCTL_SERVER_SCENE_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "server/audit/audit_replay.h"
#include "tools/valetctl/admin_client.h"
#include "tools/valetctl/lot_scene.h"

namespace valet::ctl {

// Replays rows up to a time and remembers the grants' paths on the way.
struct PastState {
  AuditReplay replay;
  GrantPaths grants;
  AuditSeq last_seq = 0;
  void Feed(const AuditRecord& row);
  std::vector<HoldRecord> Holds() const;
};

// "as of <local time> (audit log replayed through seq N)"
std::string AsOf(std::int64_t at_ms, const PastState& past);

// The first invariant the replay found broken, or nullopt: the picture then
// shows the replay, which the operator should check with audit verify.
std::optional<std::string> FirstViolation(const PastState& past);

struct ServerScene {
  Scene scene;
  std::optional<std::string> violation;  // with `at`: FirstViolation of the replay
};

// Now (no `at`) or as of `at` (ms since the Unix epoch). A failed call sets
// `failed` (the AdminClient's message) and returns CANCELLED; a replay that
// does not fit the lot returns its error.
Result<ServerScene> SceneOfServer(AdminClient& client, const std::optional<std::int64_t>& at,
                                  Outcome* failed);

}  // namespace valet::ctl

#endif  // VALET_TOOLS_VALETCTL_SERVER_SCENE_H_
