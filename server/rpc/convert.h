// The one place where Valet's domain values meet the generated proto types,
// and where a domain Status becomes a grpc::Status. Handlers convert at the
// edge with these and keep errors as values until then.
#ifndef VALET_SERVER_RPC_CONVERT_H_
#define VALET_SERVER_RPC_CONVERT_H_

#include <grpcpp/support/status.h>

#include <vector>

#include "common/status.h"
#include "server/domain/records.h"
#include "server/ledger/ledger.h"
#include "server/lot/lot.h"
#include "valet/v1/admin.pb.h"
#include "valet/v1/fleet.pb.h"
#include "valet/v1/types.pb.h"

namespace valet::rpc {

// Same number, message passed through (common/status.h numbers Code like
// grpc::StatusCode).
grpc::Status ToGrpc(const Status& status);

v1::Role ToProto(Role role);
std::optional<Role> FromProto(v1::Role role);  // nullopt for ROLE_UNSPECIFIED
v1::VertexState ToProto(HoldKind kind);
void ToProto(const Policy& policy, v1::Policy* out);
// `holds` (any order) decides which part of the path is still ahead.
void ToProto(const GrantRecord& grant, const std::vector<HoldRecord>& holds, v1::Grant* out);
// A fresh grant: everything after path[0] but its claims is ahead.
void ToProto(const Grant& grant, v1::Grant* out);
// The Drive commands a grant's life sends its car.
v1::ServerCommand NavigateCommand(const Grant& grant, const std::string& reason);
v1::ServerCommand ClearedCommand(const HandOff& handoff);
v1::ServerCommand CutCommand(const Cut& cut);
void ToProto(const Conflict& conflict, v1::Conflict* out);
void ToProto(const AuditRecord& row, v1::AuditEvent* out);

}  // namespace valet::rpc

#endif  // VALET_SERVER_RPC_CONVERT_H_
