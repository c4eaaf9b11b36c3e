// Conversion from the wire (valet.v1 messages) to what valetctl prints:
// the column list of each kind of row and the Record of one message. The
// offline mode converts database rows to the same messages first
// (AuditRecord → AuditEvent), so a row looks the same from either source.
#ifndef VALET_TOOLS_VALETCTL_PROTO_ROWS_H_
#define VALET_TOOLS_VALETCTL_PROTO_ROWS_H_

#include <string>
#include <vector>

#include "common/status.h"
#include "server/domain/records.h"
#include "tools/valetctl/output.h"
#include "valet/v1/admin.pb.h"
#include "valet/v1/types.pb.h"

namespace valet::ctl {

// "dropoff", "none", ...; "reserved", "free", ...; "idle", "driving", ...
std::string RoleText(v1::Role role);
std::string VertexStateText(v1::VertexState state);
std::string CarStateText(v1::CarState state);

std::vector<Column> LotColumns();
Record LotRecord(const v1::GetLotReply& lot);

std::vector<Column> VertexColumns();
Record VertexRecord(const v1::VertexInfo& v);

std::vector<Column> CarColumns();
Record CarRecord(const v1::CarInfo& car);

std::vector<Column> GrantColumns();
Record GrantRecord(const v1::Grant& grant);

std::vector<Column> StatsColumns();
Record StatsRecord(const v1::GetStatsReply& stats);

std::vector<Column> AuditColumns();
Record AuditRecordRow(const v1::AuditEvent& row);

// A live event: an audit row, a deadlock or a car's report, in one shape.
std::vector<Column> EventColumns();
Record EventRecord(const v1::Event& event, std::int64_t received_ms);

// The offline path: a database row as the server would send it; and back,
// to replay rows read from a server.
v1::AuditEvent ToProto(const valet::AuditRecord& row);
Result<valet::AuditRecord> FromProto(const v1::AuditEvent& event);

}  // namespace valet::ctl

#endif  // VALET_TOOLS_VALETCTL_PROTO_ROWS_H_
