#include "tools/valetctl/lot_scene.h"

#include <algorithm>
#include <set>

#include "server/audit/audit_detail.h"
#include "tools/valetctl/proto_rows.h"

namespace valet::ctl {
namespace {

std::vector<std::pair<std::int32_t, std::int32_t>> EdgesOf(const std::vector<SceneVertex>& vs) {
  std::set<std::pair<std::int32_t, std::int32_t>> edges;
  for (const SceneVertex& v : vs) {
    for (std::int32_t n : v.neighbours) edges.insert({std::min(v.id, n), std::max(v.id, n)});
  }
  return {edges.begin(), edges.end()};
}

}  // namespace

std::vector<std::int32_t> RemainingPath(const std::vector<std::int32_t>& path,
                                        const std::vector<std::int32_t>& ahead) {
  if (ahead.empty()) return {};
  const auto first = std::find(path.begin(), path.end(), ahead.front());
  if (first == path.end()) return ahead;
  std::vector<std::int32_t> out;
  if (first != path.begin()) out.push_back(*(first - 1));
  for (auto it = first; it != path.end(); ++it) {
    if (std::find(ahead.begin(), ahead.end(), *it) != ahead.end()) out.push_back(*it);
  }
  return out;
}

void GrantPaths::Feed(const AuditRecord& row) {
  if (!row.grant_id || (row.kind != AuditKind::kGrant && row.kind != AuditKind::kStop)) return;
  auto path = PathOf(row);
  if (!path) return;
  Entry& e = grants_[*row.grant_id];
  e.car = row.car_id.value_or("");
  e.path = std::move(*path);
}

Scene SceneFromServer(const v1::GetLotReply& lot, const v1::ListVerticesReply& vertices,
                      const v1::ListCarsReply& cars, const v1::ListGrantsReply& grants,
                      std::int64_t now_ms) {
  Scene scene = GeometryOf(lot, vertices);
  for (std::size_t i = 0; i < scene.vertices.size(); ++i) {
    scene.vertices[i].state = VertexStateText(vertices.vertices(static_cast<int>(i)).state());
    scene.vertices[i].holder = vertices.vertices(static_cast<int>(i)).holder();
  }
  for (const v1::CarInfo& c : cars.cars()) {
    if (c.state() == v1::CAR_LEFT || c.vertex_id() == 0) continue;  // not in the lot
    SceneCar car{c.car_id(), c.vertex_id(), c.battery(), CarStateText(c.state())};
    if (c.has_pose()) car.pose = ScenePose{c.pose().x(), c.pose().y(), c.pose().heading_rad()};
    if (now_ms > 0) {
      const double silent_ms = static_cast<double>(now_ms - c.last_report_ms());
      car.stale = c.state() == v1::CAR_LOST || c.state() == v1::CAR_DISCONNECTED ||
                  silent_ms > lot.policy().heartbeat_timeout_s() * 500;
    }
    if (c.state() == v1::CAR_WAITING && c.waiting_target() != 0) {
      car.waiting = "→ " + std::to_string(c.waiting_target()) +
                    (c.stalled().empty() ? ": " + c.waiting_for() : ": stalled: " + c.stalled());
    }
    scene.cars.push_back(std::move(car));
  }
  for (const v1::Grant& g : grants.grants()) {
    const std::vector<std::int32_t> path(g.path().begin(), g.path().end());
    const std::vector<std::int32_t> ahead(g.ahead().begin(), g.ahead().end());
    auto rest = RemainingPath(path, ahead);
    if (!rest.empty()) scene.paths.push_back(ScenePath{g.grant_id(), g.car_id(), std::move(rest)});
  }
  return scene;
}

Scene GeometryOf(const Lot& lot) {
  Scene scene;
  scene.lot_name = lot.name();
  scene.vertex_radius = lot.policy().vertex_radius;
  for (const Vertex& v : lot.vertices()) {
    scene.vertices.push_back(SceneVertex{v.id, v.position.x, v.position.y,
                                         std::string(RoleName(v.role)), "free", "", v.neighbours});
  }
  scene.edges = EdgesOf(scene.vertices);
  return scene;
}

Scene GeometryOf(const v1::GetLotReply& lot, const v1::ListVerticesReply& vertices) {
  Scene scene;
  scene.lot_name = lot.name();
  scene.vertex_radius = lot.policy().vertex_radius();
  for (const v1::VertexInfo& v : vertices.vertices()) {
    scene.vertices.push_back(SceneVertex{v.vertex_id(), v.x(), v.y(), RoleText(v.role()), "free",
                                         "", {v.neighbours().begin(), v.neighbours().end()}});
  }
  scene.edges = EdgesOf(scene.vertices);
  return scene;
}

Result<Scene> WithHolds(Scene scene, const std::vector<HoldRecord>& holds,
                        const GrantPaths& grants) {
  std::map<VertexId, SceneVertex*> by_id;
  for (SceneVertex& v : scene.vertices) by_id[v.id] = &v;
  // A car stands where it most recently arrived; a lost car somewhere in
  // its quarantined holds (drawn at the latest).
  std::map<std::string, const HoldRecord*> standing;
  std::set<GrantId> live;
  for (const HoldRecord& h : holds) {
    auto v = by_id.find(h.vertex_id);
    if (v == by_id.end()) {
      return Status::InvalidArgument("the ledger holds vertex " + std::to_string(h.vertex_id) +
                                     " (" + h.holder + ") which lot " + scene.lot_name +
                                     " does not have; give the lot the server ran with: --lot FILE");
    }
    v->second->state = std::string(HoldKindName(h.kind));
    v->second->holder = h.holder;
    if (h.grant_id) live.insert(*h.grant_id);
    if (h.kind != HoldKind::kOccupied && h.kind != HoldKind::kQuarantined) continue;
    const HoldRecord*& best = standing[h.holder];
    const bool better = best == nullptr ||
                        (h.kind == HoldKind::kOccupied && best->kind != HoldKind::kOccupied) ||
                        (h.kind == best->kind && h.since_seq > best->since_seq);
    if (better) best = &h;
  }
  for (const auto& [car, h] : standing) {
    scene.cars.push_back(
        SceneCar{car, h->vertex_id, -1, h->kind == HoldKind::kQuarantined ? "lost" : ""});
  }
  for (const auto& [id, g] : grants.grants()) {
    if (live.count(id) == 0) continue;
    std::vector<std::int32_t> ahead;
    for (std::size_t i = 1; i < g.path.size(); ++i) {
      for (const HoldRecord& h : holds) {
        if (h.vertex_id == g.path[i] && h.holder == g.car && h.kind == HoldKind::kReserved) {
          ahead.push_back(g.path[i]);
        }
      }
    }
    auto rest = RemainingPath(g.path, ahead);
    if (!rest.empty()) scene.paths.push_back(ScenePath{id, g.car, std::move(rest)});
  }
  return scene;
}

}  // namespace valet::ctl
