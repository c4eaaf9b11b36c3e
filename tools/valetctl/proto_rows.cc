#include "tools/valetctl/proto_rows.h"

namespace valet::ctl {
namespace {

std::vector<std::int32_t> Ids(const google::protobuf::RepeatedField<std::int32_t>& ids) {
  return {ids.begin(), ids.end()};
}

// Battery is a fraction on the wire; people read percent. -1: never reported.
Cell Battery(double fraction) {
  if (fraction < 0) return Cell::Null();
  Cell c = Cell::Num(fraction, 2);
  c.text = std::to_string(static_cast<int>(fraction * 100 + 0.5)) + "%";
  return c;
}

}  // namespace

std::string RoleText(v1::Role role) {
  switch (role) {
    case v1::ROLE_NONE: return "none";
    case v1::ROLE_DROPOFF: return "dropoff";
    case v1::ROLE_PICKUP: return "pickup";
    case v1::ROLE_CHARGING: return "charging";
    case v1::ROLE_PARKING: return "parking";
    default: return "unspecified";
  }
}

std::string VertexStateText(v1::VertexState state) {
  switch (state) {
    case v1::VERTEX_FREE: return "free";
    case v1::VERTEX_RESERVED: return "reserved";
    case v1::VERTEX_OCCUPIED: return "occupied";
    case v1::VERTEX_QUARANTINED: return "quarantined";
    case v1::VERTEX_BLOCKED: return "blocked";
    default: return "unspecified";
  }
}

std::string CarStateText(v1::CarState state) {
  switch (state) {
    case v1::CAR_IDLE: return "idle";
    case v1::CAR_WAITING: return "waiting";
    case v1::CAR_DRIVING: return "driving";
    case v1::CAR_OBSTRUCTED: return "obstructed";
    case v1::CAR_PAUSED: return "paused";
    case v1::CAR_LOST: return "lost";
    case v1::CAR_DISCONNECTED: return "disconnected";
    case v1::CAR_LEFT: return "left";
    case v1::CAR_FAULTED: return "faulted";
    default: return "unspecified";
  }
}

std::vector<Column> LotColumns() {
  return {{"name"}, {"vertices"}, {"edges"}, {"dropoff"}, {"pickup"}, {"charging"},
          {"parking"}, {"battery_low"}, {"battery_charged"}, {"obstruction_timeout_s"},
          {"heartbeat_timeout_s"}, {"vertex_radius"}, {"ir_obstruction_threshold"},
          {"max_wheel_speed"}, {"max_deviation"}, {"one_way_lanes"}};
}

Record LotRecord(const v1::GetLotReply& lot) {
  const v1::Policy& p = lot.policy();
  return {Cell::Str(lot.name()), Cell::Int(lot.vertex_count()), Cell::Int(lot.edge_count()),
          Cell::Ids(Ids(lot.dropoff())), Cell::Ids(Ids(lot.pickup())),
          Cell::Ids(Ids(lot.charging())), Cell::Ids(Ids(lot.parking())),
          Cell::Num(p.battery_low(), 2), Cell::Num(p.battery_charged(), 2),
          Cell::Num(p.obstruction_timeout_s(), 1), Cell::Num(p.heartbeat_timeout_s(), 1),
          Cell::Num(p.vertex_radius(), 1), Cell::Num(p.ir_obstruction_threshold(), 1),
          Cell::Num(p.max_wheel_speed(), 1), Cell::Num(p.max_deviation(), 1),
          Cell::Bool(p.one_way_lanes())};
}

std::vector<Column> VertexColumns() {
  return {{"vertex"}, {"role"}, {"x"}, {"y"}, {"state"}, {"holder"}, {"grant"}, {"neighbours"}};
}

Record VertexRecord(const v1::VertexInfo& v) {
  return {Cell::Int(v.vertex_id()), Cell::Str(RoleText(v.role())), Cell::Num(v.x(), 1),
          Cell::Num(v.y(), 1), Cell::Str(VertexStateText(v.state())),
          Cell::StrOrNull(v.holder()), Cell::IdOrNull(v.grant_id()),
          Cell::Ids(Ids(v.neighbours()))};
}

std::vector<Column> CarColumns() {
  return {{"car"},   {"state"}, {"vertex"}, {"battery"}, {"robot"},       {"epoch"},
          {"grant"}, {"ahead"}, {"holds"},  {"session", false}, {"last_report"},
          {"waits_for_target"}, {"waits_for"}, {"stalled"}};
}

Record CarRecord(const v1::CarInfo& car) {
  const bool has_grant = car.has_grant() && car.grant().grant_id() != 0;
  return {Cell::Str(car.car_id()),
          Cell::Str(CarStateText(car.state())),
          Cell::IdOrNull(car.vertex_id()),
          Battery(car.battery()),
          car.robot_id() < 0 ? Cell::Null() : Cell::Int(car.robot_id()),
          Cell::Int(car.epoch()),
          has_grant ? Cell::Int(car.grant().grant_id()) : Cell::Null(),
          has_grant ? Cell::Ids(Ids(car.grant().ahead())) : Cell::Ids({}),
          Cell::Ids(Ids(car.holds())),
          Cell::StrOrNull(car.session_id()),
          Cell::Time(car.last_report_ms()),
          Cell::IdOrNull(car.waiting_target()),
          Cell::StrOrNull(car.waiting_for()),
          Cell::StrOrNull(car.stalled())};
}

std::vector<Column> GrantColumns() {
  return {{"grant"}, {"car"}, {"epoch"}, {"path"}, {"ahead"}};
}

Record GrantRecord(const v1::Grant& g) {
  return {Cell::Int(g.grant_id()), Cell::Str(g.car_id()), Cell::Int(g.epoch()),
          Cell::Ids(Ids(g.path())), Cell::Ids(Ids(g.ahead()))};
}

std::vector<Column> StatsColumns() {
  return {{"commits"},  {"tasks"},          {"failed_commits"}, {"cars"},
          {"connected_cars"}, {"holds"},    {"active_grants"},  {"waiting_requests"},
          {"last_audit_seq"}, {"deadlocks"}, {"uptime_ms"}};
}

Record StatsRecord(const v1::GetStatsReply& s) {
  return {Cell::Int(s.commits()),         Cell::Int(s.tasks()),
          Cell::Int(s.failed_commits()),  Cell::Int(s.cars()),
          Cell::Int(s.connected_cars()),  Cell::Int(s.holds()),
          Cell::Int(s.active_grants()),   Cell::Int(s.waiting_requests()),
          Cell::Int(s.last_audit_seq()),  Cell::Int(s.deadlocks()),
          Cell::Int(s.uptime_ms())};
}

std::vector<Column> AuditColumns() {
  return {{"seq"},        {"at"},      {"kind"}, {"car"},    {"vertex"},
          {"grant"},      {"request"}, {"path"}, {"detail"}, {"prev_hash", false},
          {"hash", false}};
}

Record AuditRecordRow(const v1::AuditEvent& e) {
  return {Cell::Int(e.seq()),
          Cell::Time(e.at_ms()),
          Cell::Str(e.kind()),
          Cell::StrOrNull(e.car_id()),
          e.has_vertex_id() ? Cell::Int(e.vertex_id()) : Cell::Null(),
          Cell::IdOrNull(e.grant_id()),
          Cell::IdOrNull(e.request_id()),
          e.path().empty() ? Cell::Null()
                           : Cell::Ids(std::vector<std::int32_t>(e.path().begin(), e.path().end())),
          Cell::StrOrNull(e.detail()),
          Cell::Str(e.prev_hash()),
          Cell::Str(e.hash())};
}

namespace {
// An event line has one free-text column: the path goes in front of the
// detail, as the server's log line writes it.
std::string DetailWithPath(const v1::AuditEvent& a) {
  if (a.path().empty()) return a.detail();
  std::string out = "path=";
  for (int i = 0; i < a.path_size(); ++i) out += (i > 0 ? "," : "") + std::to_string(a.path(i));
  return a.detail().empty() ? out : out + " " + a.detail();
}
}  // namespace

std::vector<Column> EventColumns() {
  return {{"at"}, {"event"}, {"seq"}, {"kind"}, {"car"}, {"vertex"}, {"detail"}};
}

Record EventRecord(const v1::Event& event, std::int64_t received_ms) {
  if (event.has_audit()) {
    const v1::AuditEvent& a = event.audit();
    return {Cell::Time(a.at_ms()),
            Cell::Str("audit"),
            Cell::Int(a.seq()),
            Cell::Str(a.kind()),
            Cell::StrOrNull(a.car_id()),
            a.has_vertex_id() ? Cell::Int(a.vertex_id()) : Cell::Null(),
            Cell::StrOrNull(DetailWithPath(a))};
  }
  if (event.has_deadlock()) {
    std::vector<std::string> cars(event.deadlock().cars().begin(), event.deadlock().cars().end());
    std::string cycle;
    for (const std::string& c : cars) cycle += (cycle.empty() ? "" : " -> ") + c;
    if (!cars.empty()) cycle += " -> " + cars.front();
    return {Cell::Time(received_ms), Cell::Str("deadlock"), Cell::Null(), Cell::Str("deadlock"),
            Cell::Strings(cars), Cell::Null(), Cell::Str("waits: " + cycle)};
  }
  if (event.has_stall()) {
    const v1::StallEvent& st = event.stall();
    std::string chain;
    for (const std::string& c : st.chain()) chain += (chain.empty() ? "" : " -> ") + c;
    return {Cell::Time(received_ms), Cell::Str("stall"), Cell::Null(), Cell::Str("stall"),
            Cell::StrOrNull(st.car_id()), Cell::Int(st.vertex_id()),
            Cell::Str("waits: " + chain + ": " + st.why())};
  }
  const v1::CarEvent& c = event.car();
  return {Cell::Time(received_ms), Cell::Str("car"), Cell::Null(), Cell::Str(c.what()),
          Cell::StrOrNull(c.car_id()), Cell::Null(), Cell::StrOrNull(c.detail())};
}

v1::AuditEvent ToProto(const valet::AuditRecord& row) {
  v1::AuditEvent e;
  e.set_seq(row.seq);
  e.set_at_ms(row.at_ms);
  e.set_kind(std::string(AuditKindName(row.kind)));
  if (row.car_id) e.set_car_id(*row.car_id);
  if (row.vertex_id) e.set_vertex_id(*row.vertex_id);
  e.set_grant_id(row.grant_id.value_or(0));
  e.set_request_id(row.request_id.value_or(0));
  e.set_detail(row.detail);
  e.set_prev_hash(row.prev_hash);
  e.set_hash(row.hash);
  for (VertexId v : row.path) e.add_path(v);
  return e;
}

Result<valet::AuditRecord> FromProto(const v1::AuditEvent& e) {
  valet::AuditRecord row;
  row.seq = e.seq();
  row.at_ms = e.at_ms();
  auto kind = ParseAuditKind(e.kind());
  if (!kind) {
    return Status::InvalidArgument("audit row " + std::to_string(e.seq()) + " has kind '" +
                                   e.kind() + "', which this valetctl does not know; " +
                                   "use a valetctl as new as the server");
  }
  row.kind = *kind;
  if (!e.car_id().empty()) row.car_id = e.car_id();
  if (e.has_vertex_id()) row.vertex_id = e.vertex_id();
  if (e.grant_id() != 0) row.grant_id = e.grant_id();
  if (e.request_id() != 0) row.request_id = e.request_id();
  row.detail = e.detail();
  row.prev_hash = e.prev_hash();
  row.hash = e.hash();
  row.path.assign(e.path().begin(), e.path().end());
  return row;
}

}  // namespace valet::ctl
