#include "server/rpc/outlets.h"

#include <spdlog/spdlog.h>

#include "server/rpc/convert.h"

namespace valet::rpc {

Outlets::Outlets(metrics::ServerMetrics& metrics, ManagerLoop& manager, std::size_t max_watchers,
                 std::size_t watcher_queue)
    : metrics_(metrics), manager_(manager), events_(max_watchers, watcher_queue) {}

LedgerListener Outlets::Listener() {
  LedgerListener l;
  l.on_audit = [this](const AuditRecord& row) {
    metrics_.CountAuditRow(row);
    // One structured line per committed change: the operator's tail -f.
    spdlog::info("event={} seq={} car={} vertex={} grant={} request={}{}{} {}",
                 AuditKindName(row.kind), row.seq, row.car_id.value_or("-"),
                 row.vertex_id ? std::to_string(*row.vertex_id) : std::string("-"),
                 row.grant_id ? std::to_string(*row.grant_id) : std::string("-"),
                 row.request_id ? std::to_string(*row.request_id) : std::string("-"),
                 row.path.empty() ? "" : " path=", FormatPath(row.path), row.detail);
    v1::Event e;
    ToProto(row, e.mutable_audit());
    events_.Publish(e);
    // An unblock, a leave, a withdrawn request... can serve a queued
    // pick-up or a car awaiting space, and no car report will say so.
    if (MayUnblockDecisions(row.kind) && !lot_change_queued_.exchange(true)) {
      manager_.Post([this](ParkingManager& m) {
        lot_change_queued_ = false;  // before it looks: a change after this posts again
        m.OnLotChanged();
      });
    }
  };
  l.on_granted = [this](RequestId request, const Grant& grant) { board_.Post(request, grant); };
  // Pipelined grants (rules.h F3, F4): the follower hears at once that it
  // may enter, or that its grant now ends earlier.
  l.on_handoff = [this](const HandOff& h) {
    if (!sessions_.Push(h.car_id, ClearedCommand(h))) {
      spdlog::warn("event=cleared_undelivered car={} grant={} vertex={} why=\"not connected; "
                   "its Welcome on reconnect carries the grant's claims\"",
                   h.car_id, h.grant_id, h.vertex);
    }
  };
  l.on_cut = [this](const Cut& cut) {
    if (!sessions_.Push(cut.car_id, CutCommand(cut))) {
      spdlog::warn("event=cut_undelivered car={} grant={} before={}", cut.car_id, cut.grant_id,
                   cut.before);
    }
    if (!cut.requeued) return;
    // The re-queued rest is granted under the old request id, after the
    // call that asked for it has returned: it reaches the car as a Navigate.
    auto push = [this, car = cut.car_id](const Grant& grant) {
      if (!sessions_.Push(car, NavigateCommand(grant, "the rest of a cut grant"))) {
        spdlog::warn("event=navigate_undelivered car={} grant={} why=\"not connected\"", car,
                     grant.grant_id);
      }
    };
    // An earlier grant of that request nobody took is stale now.
    if (auto posted = board_.Take(*cut.requeued); posted && posted->grant_id > cut.grant_id) {
      push(*posted);
      return;
    }
    board_.WhenGranted(*cut.requeued, push);
  };
  l.on_deadlock = [this](const std::vector<std::string>& cycle) {
    std::string text;
    for (const std::string& car : cycle) text += car + " ";
    spdlog::warn("event=deadlock cars=[{}]", text);
    v1::Event e;
    for (const std::string& car : cycle) e.mutable_deadlock()->add_cars(car);
    events_.Publish(e);
    manager_.Post([](ParkingManager& m) { m.OnStall(); });  // a ring is broken by make_room
  };
  l.on_stall = [this](const Stall& stall) {
    spdlog::warn("event=stall car={} request={} chain=\"{}\"", stall.car_id, stall.request_id,
                 stall.Describe());
    v1::Event e;
    v1::StallEvent* out = e.mutable_stall();
    out->set_car_id(stall.car_id);
    out->set_request_id(static_cast<std::int64_t>(stall.request_id));
    for (const std::string& car : stall.chain) out->add_chain(car);
    out->set_vertex_id(static_cast<std::int32_t>(stall.at));
    out->set_blocker(stall.blocker);
    out->set_why(stall.why);
    events_.Publish(e);
    // The manager moves a parked blocker aside when it can (make_room).
    manager_.Post([](ParkingManager& m) { m.OnStall(); });
  };
  return l;
}

void Outlets::PublishCarEvent(const std::string& car_id, const std::string& what,
                              const std::string& detail) {
  spdlog::info("event=car_{} car={} {}", what, car_id, detail);
  v1::Event e;
  e.mutable_car()->set_car_id(car_id);
  e.mutable_car()->set_what(what);
  e.mutable_car()->set_detail(detail);
  events_.Publish(e);
}

}  // namespace valet::rpc
