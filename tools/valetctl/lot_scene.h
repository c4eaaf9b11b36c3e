// What `render` draws: the lot's geometry with each vertex's state, the cars
// and the part of each grant still ahead. Built either from a live server's
// answers or from the ledger's records (a database, or the audit log replayed
// up to a time), so the SVG writer knows nothing of where it came from.
#ifndef VALET_TOOLS_VALETCTL_LOT_SCENE_H_
#define VALET_TOOLS_VALETCTL_LOT_SCENE_H_

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "server/domain/records.h"
#include "server/lot/lot.h"
#include "valet/v1/admin.pb.h"

namespace valet::ctl {

struct SceneVertex {
  std::int32_t id = 0;
  double x = 0;  // simulator units, y up
  double y = 0;
  std::string role;   // "none", "dropoff", "pickup", "charging", "parking"
  std::string state;  // "free", "reserved", "occupied", "quarantined", "blocked"
  std::string holder;
  std::vector<std::int32_t> neighbours;
};

// Where a car last said it was (ListCars' pose).
struct ScenePose {
  double x = 0;  // simulator units, y up
  double y = 0;
  double heading_rad = 0;  // counter-clockwise from +x
};

struct SceneCar {
  std::string id;
  std::int32_t vertex = 0;  // where it is drawn when it has no pose
  double battery = -1;      // fraction; -1 unknown (offline: not in the database)
  std::string state;        // "driving", "lost", ... ; empty when unknown
  std::optional<ScenePose> pose = std::nullopt;  // drawn there, pointing its heading
  bool stale = false;       // has not reported for a while (or is lost): drawn faded
  std::string waiting = std::string();  // "→ 10: vertex 10 reserved by car-2" while it waits
};

struct ScenePath {
  std::int64_t grant = 0;
  std::string car;
  std::vector<std::int32_t> vertices;  // from where the car is, through what it still holds ahead
};

struct Scene {
  std::string lot_name;
  std::string source;  // "valet-server at 127.0.0.1:50051", "database valet.db"
  std::string when;    // "now (…)", "as of … (audit replayed to seq 42)"
  double vertex_radius = 4;
  std::vector<SceneVertex> vertices;  // ascending id
  std::vector<std::pair<std::int32_t, std::int32_t>> edges;  // undirected, each once, a < b
  std::vector<SceneCar> cars;
  std::vector<ScenePath> paths;
};

// The vertices of `path` from the one before the first of `ahead` (where the
// car stands or last stood) to the end; empty when nothing is ahead.
std::vector<std::int32_t> RemainingPath(const std::vector<std::int32_t>& path,
                                        const std::vector<std::int32_t>& ahead);

// Every grant's path as the audit log tells it: "grant" rows give it,
// "stop" rows cut it short. Feed rows in seq order.
class GrantPaths {
 public:
  void Feed(const AuditRecord& row);
  struct Entry {
    std::string car;
    std::vector<VertexId> path;
  };
  const std::map<GrantId, Entry>& grants() const { return grants_; }

 private:
  std::map<GrantId, Entry> grants_;
};

// A live server's view: GetLot, ListVertices, ListCars, ListGrants. With
// `now_ms`, a connected car that has not reported for half the lot's
// heartbeat timeout is marked stale (it is about to be lost), as is a lost
// or disconnected one; 0 judges nothing.
Scene SceneFromServer(const v1::GetLotReply& lot, const v1::ListVerticesReply& vertices,
                      const v1::ListCarsReply& cars, const v1::ListGrantsReply& grants,
                      std::int64_t now_ms = 0);

// The lot's geometry without any state, from a lot file or a server.
Scene GeometryOf(const Lot& lot);
Scene GeometryOf(const v1::GetLotReply& lot, const v1::ListVerticesReply& vertices);

// Puts the ledger's holds on `geometry`: vertex states, cars where they
// stand, and each grant with a hold left. INVALID_ARGUMENT naming the vertex
// when a hold is on a vertex the lot does not have (the wrong --lot).
Result<Scene> WithHolds(Scene geometry, const std::vector<HoldRecord>& holds,
                        const GrantPaths& grants);

}  // namespace valet::ctl

#endif  // VALET_TOOLS_VALETCTL_LOT_SCENE_H_
