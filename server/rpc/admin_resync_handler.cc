// Admin.ResyncCar: an operator resyncs a stopped car on the vertex its
// robot stands on (rules.h, C4); the ledger checks the car's last reported
// pose, server/rpc/car_resync.cc tells the car.
#include "common/caller_text.h"
#include "server/rpc/admin_handlers.h"
#include "server/rpc/car_resync.h"
#include "server/rpc/convert.h"

namespace valet::rpc {

grpc::Status HandleResyncCar(RpcCore& core, const v1::ResyncCarRequest& request,
                             v1::ResyncCarReply* reply) {
  if (Status bad = CheckCarId("car_id", request.car_id()); !bad.ok()) return ToGrpc(bad);
  if (Status bad = core.CheckText("reason", request.reason(), true); !bad.ok()) return ToGrpc(bad);
  auto done = ResyncCar(core, request.car_id(), request.vertex_id(), request.reason(), false);
  if (!done.ok()) return ToGrpc(done.status());
  for (VertexId v : done->released) reply->add_released(v);
  reply->set_distance(done->distance);
  return grpc::Status::OK;
}

}  // namespace valet::rpc
