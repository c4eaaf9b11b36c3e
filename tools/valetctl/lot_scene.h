// What `render` draws: the lot's geometry with each vertex's state, the cars
// and the part of each grant still ahead. Built either from a live server's
// answers or from the ledger's records (a database, or the audit log replayed
// up to a time), so the SVG writer knows nothing of where it came from.
#ifndef VALET_TOOLS_VALETCTL_LOT_SCENE_H_
#define VALET_TOOLS_VALETCTL_LOT_SCENE_H_

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "server/lot/lot.h"
#include "server/store/records.h"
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

struct SceneCar {
  std::string id;
  std::int32_t vertex = 0;  // where it is drawn
  double battery = -1;      // fraction; -1 unknown (offline: not in the database)
  std::string state;        // "driving", "lost", ... ; empty when unknown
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

// A live server's view: GetLot, ListVertices, ListCars, ListGrants.
Scene SceneFromServer(const v1::GetLotReply& lot, const v1::ListVerticesReply& vertices,
                      const v1::ListCarsReply& cars, const v1::ListGrantsReply& grants);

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
