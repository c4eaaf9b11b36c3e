// Fleet.GetMap: the lot's geometry and policy for a car, from the Lot alone.
// It never reads the ledger, so a car learns nothing of other cars' holds.
#include "server/rpc/convert.h"
#include "server/rpc/fleet_handlers.h"

namespace valet::rpc {

grpc::Status HandleGetMap(RpcCore& core, const v1::GetMapRequest& /*request*/,
                          v1::GetMapReply* reply) {
  const Lot& lot = core.lot();
  reply->set_lot_name(lot.name());
  ToProto(lot.policy(), reply->mutable_policy());
  for (const Vertex& v : lot.vertices()) {
    v1::MapVertex* out = reply->add_vertices();
    out->set_vertex_id(v.id);
    out->set_role(ToProto(v.role));
    out->set_x(v.position.x);
    out->set_y(v.position.y);
    for (VertexId n : v.neighbours) out->add_neighbours(n);
  }
  return grpc::Status::OK;
}

}  // namespace valet::rpc
