// Admin vertex overrides: block, unblock, force-release. Each needs a reason,
// which the ledger writes to the audit log with the change.
#include "server/rpc/admin_handlers.h"
#include "server/rpc/convert.h"

namespace valet::rpc {

grpc::Status HandleBlockVertex(RpcCore& core, const v1::BlockVertexRequest& request,
                               v1::BlockVertexReply* /*reply*/) {
  if (Status bad = core.CheckText("reason", request.reason(), true); !bad.ok()) return ToGrpc(bad);
  return ToGrpc(core.ledger().Block(request.vertex_id(), request.reason()));
}

grpc::Status HandleUnblockVertex(RpcCore& core, const v1::UnblockVertexRequest& request,
                                 v1::UnblockVertexReply* /*reply*/) {
  if (Status bad = core.CheckText("reason", request.reason(), true); !bad.ok()) return ToGrpc(bad);
  return ToGrpc(core.ledger().Unblock(request.vertex_id(), request.reason()));
}

grpc::Status HandleForceRelease(RpcCore& core, const v1::ForceReleaseRequest& request,
                                v1::ForceReleaseReply* reply) {
  if (Status bad = core.CheckText("reason", request.reason(), true); !bad.ok()) return ToGrpc(bad);
  auto read = core.ledger().ReadSnapshot(SnapshotDetail::kRecords);
  if (!read.ok()) return ToGrpc(read.status());
  std::string holder;
  for (const HoldRecord& h : read->holds) {
    if (h.vertex_id == request.vertex_id()) holder = h.holder;
  }
  Status released = core.ledger().ForceRelease(request.vertex_id(), request.reason());
  if (!released.ok()) return ToGrpc(released);
  reply->set_was_holder(holder);
  return grpc::Status::OK;
}

}  // namespace valet::rpc
