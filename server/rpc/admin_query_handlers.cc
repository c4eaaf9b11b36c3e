// Admin queries: the lot, its vertices, cars, grants and counters, from one
// ledger snapshot each (a consistent view) plus the session registry.
#include <map>

#include "server/rpc/admin_handlers.h"
#include "server/rpc/convert.h"

namespace valet::rpc {
namespace {

v1::CarState StateOf(const CarRecord& car, const std::optional<CarSession>& session,
                     bool waiting, bool driving) {
  if (!car.active) return v1::CAR_LEFT;
  if (car.lost) return v1::CAR_LOST;
  if (!session || !session->sink) return v1::CAR_DISCONNECTED;
  if (session->faulted) return v1::CAR_FAULTED;
  if (session->obstructed) return v1::CAR_OBSTRUCTED;
  if (session->paused) return v1::CAR_PAUSED;
  if (waiting) return v1::CAR_WAITING;
  if (driving) return v1::CAR_DRIVING;
  return v1::CAR_IDLE;
}

}  // namespace

grpc::Status HandleGetLot(RpcCore& core, const v1::GetLotRequest& /*request*/,
                          v1::GetLotReply* reply) {
  const Lot& lot = core.lot();
  reply->set_name(lot.name());
  ToProto(lot.policy(), reply->mutable_policy());
  reply->set_vertex_count(static_cast<std::int32_t>(lot.vertices().size()));
  reply->set_edge_count(static_cast<std::int32_t>(lot.edge_count()));
  for (VertexId v : lot.WithRole(Role::kDropoff)) reply->add_dropoff(v);
  for (VertexId v : lot.WithRole(Role::kPickup)) reply->add_pickup(v);
  for (VertexId v : lot.WithRole(Role::kCharging)) reply->add_charging(v);
  for (VertexId v : lot.WithRole(Role::kParking)) reply->add_parking(v);
  return grpc::Status::OK;
}

grpc::Status HandleListVertices(RpcCore& core, const v1::ListVerticesRequest& request,
                                v1::ListVerticesReply* reply) {
  std::optional<Role> only;
  if (request.role() != v1::ROLE_UNSPECIFIED) {
    only = FromProto(request.role());
    if (!only) {
      return {grpc::StatusCode::INVALID_ARGUMENT,
              "unknown role " + std::to_string(request.role()) + "; use ROLE_NONE..ROLE_PARKING"};
    }
  }
  auto read = core.ledger().ReadSnapshot(SnapshotDetail::kRecords);
  if (!read.ok()) return ToGrpc(read.status());
  const LedgerSnapshot& snap = *read;
  std::map<VertexId, const HoldRecord*> holds;
  for (const HoldRecord& h : snap.holds) holds[h.vertex_id] = &h;
  for (const Vertex& v : core.lot().vertices()) {
    if (only && v.role != *only) continue;
    v1::VertexInfo* info = reply->add_vertices();
    info->set_vertex_id(v.id);
    info->set_role(ToProto(v.role));
    info->set_x(v.position.x);
    info->set_y(v.position.y);
    for (VertexId n : v.neighbours) info->add_neighbours(n);
    auto h = holds.find(v.id);
    if (h == holds.end()) {
      info->set_state(v1::VERTEX_FREE);
      continue;
    }
    info->set_state(ToProto(h->second->kind));
    info->set_holder(h->second->holder);
    if (h->second->grant_id) info->set_grant_id(*h->second->grant_id);
  }
  return grpc::Status::OK;
}

grpc::Status HandleListCars(RpcCore& core, const v1::ListCarsRequest& /*request*/,
                            v1::ListCarsReply* reply) {
  auto read = core.ledger().ReadSnapshot();
  if (!read.ok()) return ToGrpc(read.status());
  const LedgerSnapshot& snap = *read;
  for (const CarRecord& car : snap.cars) {
    const std::optional<CarSession> session = core.sessions().FindCar(car.car_id);
    const GrantRecord* grant = nullptr;
    for (const GrantRecord& g : snap.active_grants) {
      if (g.car_id == car.car_id) grant = &g;
    }
    const RequestRecord* waiting = nullptr;
    for (const RequestRecord& r : snap.waiting) {
      if (r.car_id == car.car_id) waiting = &r;
    }
    v1::CarInfo* info = reply->add_cars();
    if (waiting != nullptr) {
      info->set_waiting_request_id(static_cast<std::int64_t>(waiting->request_id));
      info->set_waiting_target(static_cast<std::int32_t>(waiting->path.back()));
      if (auto it = snap.waiting_for.find(waiting->request_id); it != snap.waiting_for.end()) {
        info->set_waiting_for(it->second);
      }
      for (const Stall& stall : snap.stalls) {
        if (stall.request_id == waiting->request_id) info->set_stalled(stall.Describe());
      }
    }
    info->set_car_id(car.car_id);
    info->set_state(StateOf(car, session, waiting != nullptr, grant != nullptr));
    info->set_epoch(car.epoch);
    VertexId occupied = 0;
    for (const HoldRecord& h : snap.holds) {
      if (h.holder != car.car_id) continue;
      info->add_holds(h.vertex_id);
      if (h.kind == HoldKind::kOccupied && occupied == 0) occupied = h.vertex_id;
    }
    info->set_vertex_id(session && session->vertex != 0 ? session->vertex : occupied);
    info->set_battery(session ? session->battery : -1);
    info->set_robot_id(session ? session->robot_id : -1);
    if (session) {
      if (session->sink && !session->lost) info->set_session_id(session->session_id);
      info->set_last_report_ms(session->last_report_ms);
      if (session->map_pose) {
        v1::CarPose* pose = info->mutable_pose();
        pose->set_x(session->map_pose->x());
        pose->set_y(session->map_pose->y());
        pose->set_heading_rad(session->map_pose->heading_rad());
        pose->set_next_vertex_id(session->map_pose->next_vertex_id());
        pose->set_at_ms(session->map_pose_ms);
      }
    }
    if (grant != nullptr) ToProto(*grant, snap.holds, info->mutable_grant());
  }
  return grpc::Status::OK;
}

grpc::Status HandleListGrants(RpcCore& core, const v1::ListGrantsRequest& /*request*/,
                              v1::ListGrantsReply* reply) {
  auto read = core.ledger().ReadSnapshot(SnapshotDetail::kRecords);
  if (!read.ok()) return ToGrpc(read.status());
  const LedgerSnapshot& snap = *read;
  for (const GrantRecord& g : snap.active_grants) ToProto(g, snap.holds, reply->add_grants());
  return grpc::Status::OK;
}

grpc::Status HandleGetStats(RpcCore& core, const v1::GetStatsRequest& /*request*/,
                            v1::GetStatsReply* reply) {
  const LedgerStats stats = core.ledger().Stats();
  auto read = core.ledger().ReadSnapshot();
  if (!read.ok()) return ToGrpc(read.status());
  const LedgerSnapshot& snap = *read;
  reply->set_commits(static_cast<std::int64_t>(stats.commits));
  reply->set_tasks(static_cast<std::int64_t>(stats.tasks));
  reply->set_failed_commits(static_cast<std::int64_t>(stats.failed_commits));
  reply->set_cars(static_cast<std::int32_t>(snap.cars.size()));
  reply->set_connected_cars(static_cast<std::int32_t>(core.sessions().connected()));
  reply->set_holds(static_cast<std::int32_t>(snap.holds.size()));
  reply->set_active_grants(static_cast<std::int32_t>(snap.active_grants.size()));
  reply->set_waiting_requests(static_cast<std::int32_t>(snap.waiting.size()));
  reply->set_last_audit_seq(snap.last_seq);
  reply->set_deadlocks(static_cast<std::int32_t>(snap.deadlocks.size()));
  reply->set_uptime_ms(std::chrono::duration_cast<std::chrono::milliseconds>(
                           std::chrono::steady_clock::now() - core.started())
                           .count());
  return grpc::Status::OK;
}

}  // namespace valet::rpc
