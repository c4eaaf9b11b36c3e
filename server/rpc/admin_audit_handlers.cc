// Admin.QueryAudit (the log, from its own read connection, never the writer)
// and Admin.WatchEvents (live fan-out from the ledger's listener).

#include "common/caller_text.h"
#include "server/rpc/admin_handlers.h"
#include "server/rpc/convert.h"

namespace valet::rpc {

grpc::Status HandleQueryAudit(RpcCore& core, grpc::ServerContext* context,
                              const v1::QueryAuditRequest& request,
                              grpc::ServerWriter<v1::AuditEvent>* writer) {
  const RpcLimits& limits = core.limits();
  if (request.limit() < 0 || request.limit() > limits.max_audit_rows) {
    return {grpc::StatusCode::INVALID_ARGUMENT,
            "limit must be 0 (default " + std::to_string(limits.default_audit_rows) + ") to " +
                std::to_string(limits.max_audit_rows) + ", got " + std::to_string(request.limit())};
  }
  if (request.after_seq() < 0) {
    return {grpc::StatusCode::INVALID_ARGUMENT,
            "after_seq must be >= 0 (0: from the first row), got " +
                std::to_string(request.after_seq())};
  }
  if (request.has_since_ms() && request.has_until_ms() && request.since_ms() >= request.until_ms()) {
    return {grpc::StatusCode::INVALID_ARGUMENT,
            "since_ms must be before until_ms (the range is [since_ms, until_ms))"};
  }
  if (request.has_kind() && request.kind().empty()) {
    return {grpc::StatusCode::INVALID_ARGUMENT, "kind is empty; leave it unset for every kind"};
  }
  std::optional<AuditKind> kind;
  if (request.has_kind()) {
    kind = ParseAuditKind(request.kind());
    if (!kind) {
      return {grpc::StatusCode::INVALID_ARGUMENT,
              "kind " + QuoteForMessage(request.kind()) +
                  " can match no row: it is none of the audit kinds (" +
                  std::string(AuditKindNames()) + ")"};
    }
  }
  // A filter that can match no row of this lot is a mistake to say, not an
  // empty answer to give.
  if (request.has_car_id()) {
    if (request.car_id().empty()) {
      return {grpc::StatusCode::INVALID_ARGUMENT, "car_id is empty; leave it unset for every car"};
    }
    if (Status bad = CheckCarId("car_id", request.car_id()); !bad.ok()) return ToGrpc(bad);
  }
  if (request.has_vertex_id() && !core.lot().Contains(request.vertex_id())) {
    return {grpc::StatusCode::INVALID_ARGUMENT,
            "vertex_id " + std::to_string(request.vertex_id()) + " is not in lot '" +
                core.lot().name() + "'; see ListVertices, or leave it unset for every vertex"};
  }
  if ((request.has_since_ms() && request.since_ms() < 0) ||
      (request.has_until_ms() && request.until_ms() < 0)) {
    return {grpc::StatusCode::INVALID_ARGUMENT,
            "since_ms and until_ms are ms since the Unix epoch and must be >= 0"};
  }
  AuditQuery query;
  if (request.has_car_id()) query.car_id = request.car_id();
  if (request.has_vertex_id()) query.vertex_id = request.vertex_id();
  query.kind = kind;
  if (request.has_since_ms()) query.since_ms = request.since_ms();
  if (request.has_until_ms()) query.until_ms = request.until_ms();
  query.after_seq = request.after_seq();
  query.limit = static_cast<std::size_t>(request.limit() == 0 ? limits.default_audit_rows
                                                              : request.limit());
  auto source = core.OpenAudit();
  if (!source.ok()) return ToGrpc(source.status());
  bool broken = false;
  Status read = (*source)->ReadAudit(query, [&](const AuditRecord& row) {
    if (context->IsCancelled()) return false;
    v1::AuditEvent e;
    ToProto(row, &e);
    broken = !writer->Write(e);
    return !broken;
  });
  if (context->IsCancelled() || broken) {
    return {grpc::StatusCode::CANCELLED, "the caller went away"};
  }
  return ToGrpc(read);
}

grpc::Status HandleWatchEvents(RpcCore& core, grpc::ServerContext* context,
                               const v1::WatchEventsRequest& request,
                               grpc::ServerWriter<v1::Event>* writer) {
  std::optional<std::string> car;
  if (request.has_car_id()) {
    // A car not (yet) in the lot may be watched; an id no car can have may not.
    if (request.car_id().empty()) {
      return {grpc::StatusCode::INVALID_ARGUMENT, "car_id is empty; leave it unset for every car"};
    }
    if (Status bad = CheckCarId("car_id", request.car_id()); !bad.ok()) return ToGrpc(bad);
    car = request.car_id();
  }
  auto sub = core.events().Subscribe(car);
  if (!sub.ok()) return ToGrpc(sub.status());
  // Tell the watcher it is subscribed: events from now on will reach it, so a
  // client can wait for this before acting (no race with its first event).
  writer->SendInitialMetadata();
  grpc::Status out = grpc::Status::OK;
  while (!context->IsCancelled()) {
    auto event = (*sub)->Next(std::chrono::milliseconds(100));
    if (event) {
      if (!writer->Write(*event)) break;
      continue;
    }
    if (Status ended = (*sub)->status(); !ended.ok()) {
      out = ToGrpc(ended);
      break;
    }
  }
  core.events().Unsubscribe(*sub);
  return out;
}

}  // namespace valet::rpc
