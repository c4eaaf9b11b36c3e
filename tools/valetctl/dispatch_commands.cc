// Commands to cars: send, dropoff, pickup, pause, resume, takeover, resync, and the
// lot's ordered shutdown. Every one is audited by the server with its reason.
#include <memory>

#include "tools/valetctl/commands.h"
#include "tools/valetctl/proto_rows.h"

namespace valet::ctl {
namespace {

std::vector<std::int32_t> Ids(const google::protobuf::RepeatedField<std::int32_t>& ids) {
  return {ids.begin(), ids.end()};
}

Outcome Send(Ctl& ctl, const std::string& car, int vertex, const std::string& reason) {
  AdminClient client = ctl.Client();
  grpc::ClientContext context;
  client.Prepare(context);
  v1::SendCarRequest request;
  request.set_car_id(car);
  request.set_target_vertex_id(vertex);
  request.set_reason(reason);
  v1::SendCarReply reply;
  if (auto s = client.stub().SendCar(&context, request, &reply); !s.ok()) {
    return client.Failed("SendCar", s);
  }
  std::vector<std::string> waiting_for;
  for (const auto& c : reply.waiting_for()) waiting_for.push_back(c.description());
  const bool granted = reply.has_grant() && reply.grant().grant_id() != 0;
  PrintObject(ctl.format(), *ctl.out,
              {{"car"}, {"target"}, {"request"}, {"outcome"}, {"grant"}, {"path"}, {"waiting_for"}},
              {Cell::Str(car), Cell::Int(vertex), Cell::Int(reply.request_id()),
               Cell::Str(granted ? "granted" : "waiting"),
               granted ? Cell::Int(reply.grant().grant_id()) : Cell::Null(),
               granted ? Cell::Ids(Ids(reply.grant().path())) : Cell::Ids({}),
               Cell::Strings(waiting_for)});
  return Outcome::Ok();
}

Outcome DropOff(Ctl& ctl, const std::string& car) {
  AdminClient client = ctl.Client();
  grpc::ClientContext context;
  client.Prepare(context);
  v1::DropOffRequest request;
  request.set_car_id(car);
  v1::DropOffReply reply;
  if (auto s = client.stub().DropOff(&context, request, &reply); !s.ok()) {
    return client.Failed("DropOff", s);
  }
  PrintObject(ctl.format(), *ctl.out, {{"car"}, {"decision"}, {"target"}},
              {Cell::Str(car), Cell::Str(reply.decision()), Cell::IdOrNull(reply.target_vertex_id())});
  return Outcome::Ok();
}

Outcome Pickup(Ctl& ctl, const std::string& car) {
  AdminClient client = ctl.Client();
  grpc::ClientContext context;
  client.Prepare(context);
  v1::RequestPickupRequest request;
  request.set_car_id(car);
  v1::RequestPickupReply reply;
  if (auto s = client.stub().RequestPickup(&context, request, &reply); !s.ok()) {
    return client.Failed("RequestPickup", s);
  }
  PrintObject(ctl.format(), *ctl.out,
              {{"pickup"}, {"car"}, {"pickup_vertex"}, {"queued"}, {"position"}},
              {Cell::Int(reply.pickup_id()), Cell::StrOrNull(reply.car_id()),
               Cell::IdOrNull(reply.pickup_vertex_id()), Cell::Bool(reply.queued()),
               reply.queued() ? Cell::Int(reply.position()) : Cell::Null()});
  return Outcome::Ok();
}

// Pause and Resume share their shape: one car or, with none named, all.
template <typename Request, typename Reply, typename Call>
Outcome TellCars(Ctl& ctl, const char* rpc, const char* column, const std::string& car,
                 const std::string& reason, Call call) {
  AdminClient client = ctl.Client();
  grpc::ClientContext context;
  client.Prepare(context);
  Request request;
  request.set_car_id(car);
  request.set_reason(reason);
  Reply reply;
  if (auto s = call(client.stub(), &context, request, &reply); !s.ok()) {
    return client.Failed(rpc, s);
  }
  std::vector<std::string> cars(reply.cars().begin(), reply.cars().end());
  PrintObject(ctl.format(), *ctl.out, {{column}, {"reason"}},
              {Cell::Strings(cars), Cell::Str(reason)});
  if (cars.empty() && ctl.format() == Format::kTable) {
    *ctl.err << "valetctl: no car was connected to be told\n";
  }
  return Outcome::Ok();
}

Outcome Shutdown(Ctl& ctl, const std::string& reason) {
  AdminClient client = ctl.Client();
  grpc::ClientContext context;
  client.Prepare(context);
  v1::ShutdownRequest request;
  request.set_reason(reason);
  v1::ShutdownReply reply;
  if (auto s = client.stub().Shutdown(&context, request, &reply); !s.ok()) {
    return client.Failed("Shutdown", s);
  }
  std::vector<std::string> stopping(reply.stopping().begin(), reply.stopping().end());
  PrintObject(ctl.format(), *ctl.out,
              {{"cars_told"}, {"requests_withdrawn"}, {"stopping"}, {"deadline"}, {"reason"}},
              {Cell::Int(reply.cars_told()), Cell::Int(reply.requests_withdrawn()),
               Cell::Strings(stopping), Cell::Time(reply.deadline_ms()), Cell::Str(reason)});
  return Outcome::Ok();
}

struct CarArgs {
  std::string car;
  int vertex = 0;
  std::string reason;
};

Outcome TakeOver(Ctl& ctl, const std::string& car, const std::string& reason) {
  AdminClient client = ctl.Client();
  grpc::ClientContext context;
  client.Prepare(context);
  v1::TakeOverCarRequest request;
  request.set_car_id(car);
  request.set_reason(reason);
  v1::TakeOverCarReply reply;
  if (auto s = client.stub().TakeOverCar(&context, request, &reply); !s.ok()) {
    return client.Failed("TakeOverCar", s);
  }
  PrintObject(ctl.format(), *ctl.out,
              {{"car"}, {"ended_session"}, {"robot"}, {"in_doubt"}, {"reason"}},
              {Cell::Str(car), Cell::StrOrNull(reply.ended_session_id()),
               reply.robot_id() < 0 ? Cell::Null() : Cell::Int(reply.robot_id()),
               Cell::Ids(Ids(reply.in_doubt())), Cell::Str(reason)});
  return Outcome::Ok();
}

Outcome Resync(Ctl& ctl, const CarArgs& a) {
  AdminClient client = ctl.Client();
  grpc::ClientContext context;
  client.Prepare(context);
  v1::ResyncCarRequest request;
  request.set_car_id(a.car);
  request.set_vertex_id(a.vertex);
  request.set_reason(a.reason);
  v1::ResyncCarReply reply;
  if (auto s = client.stub().ResyncCar(&context, request, &reply); !s.ok()) {
    return client.Failed("ResyncCar", s);
  }
  PrintObject(ctl.format(), *ctl.out, {{"car"}, {"vertex"}, {"distance"}, {"released"}, {"reason"}},
              {Cell::Str(a.car), Cell::Int(a.vertex), Cell::Num(reply.distance(), 2),
               Cell::Ids(Ids(reply.released())), Cell::Str(a.reason)});
  return Outcome::Ok();
}

}  // namespace

void AddDispatchCommands(CLI::App& app, Ctl& ctl) {
  {
    auto args = std::make_shared<CarArgs>();
    auto* cmd = app.add_subcommand(
        "send", "dispatch a connected car to a vertex; waits in line if it is taken (SendCar)");
    cmd->add_option("CAR", args->car, "the car, e.g. car-1")->required();
    cmd->add_option("VERTEX", args->vertex, "the target vertex (one with a role)")->required();
    cmd->add_option("--reason", args->reason, "written to the audit log");
    cmd->callback([&ctl, args] {
      ctl.action = [&ctl, args] { return Send(ctl, args->car, args->vertex, args->reason); };
    });
  }
  {
    auto args = std::make_shared<CarArgs>();
    auto* cmd = app.add_subcommand("dropoff", "a user left CAR at drop-off: the manager sends it to charging or parking (DropOff)");
    cmd->add_option("CAR", args->car, "the car standing on a drop-off vertex")->required();
    cmd->callback([&ctl, args] { ctl.action = [&ctl, args] { return DropOff(ctl, args->car); }; });
  }
  {
    auto args = std::make_shared<CarArgs>();
    auto* cmd = app.add_subcommand("pickup", "a user wants CAR (or any ready car) back at pick-up (RequestPickup)");
    cmd->add_option("CAR", args->car, "the car the user wants back; omit for any ready car");
    cmd->callback([&ctl, args] { ctl.action = [&ctl, args] { return Pickup(ctl, args->car); }; });
  }
  for (const bool pause : {true, false}) {
    auto args = std::make_shared<CarArgs>();
    auto* cmd = app.add_subcommand(
        pause ? "pause" : "resume",
        pause ? "emergency stop of CAR, or of every connected car: they keep their holds (Pause)"
              : "lift a pause of CAR, or of every connected car (Resume)");
    cmd->add_option("CAR", args->car, "the car; omit for every connected car");
    cmd->add_option("--reason", args->reason, "written to the audit log");
    cmd->callback([&ctl, args, pause] {
      ctl.action = [&ctl, args, pause] {
        const std::string reason =
            args->reason.empty() ? DefaultReason(pause ? "pause" : "resume") : args->reason;
        if (pause) {
          return TellCars<v1::PauseRequest, v1::PauseReply>(
              ctl, "Pause", "paused", args->car, reason,
              [](v1::Admin::Stub& s, grpc::ClientContext* c, const v1::PauseRequest& r,
                 v1::PauseReply* out) { return s.Pause(c, r, out); });
        }
        return TellCars<v1::ResumeRequest, v1::ResumeReply>(
            ctl, "Resume", "resumed", args->car, reason,
            [](v1::Admin::Stub& s, grpc::ClientContext* c, const v1::ResumeRequest& r,
               v1::ResumeReply* out) { return s.Resume(c, r, out); });
      };
    });
  }
  {
    auto args = std::make_shared<CarArgs>();
    auto* cmd = app.add_subcommand(
        "takeover",
        "end CAR's session so that another process may drive it; the old process may not come "
        "back and everything the car holds stays quarantined, in doubt (TakeOverCar)");
    cmd->add_option("CAR", args->car, "the car, e.g. car-1")->required();
    cmd->add_option("--reason", args->reason, "why; written to the audit log")->required();
    cmd->callback([&ctl, args] {
      ctl.action = [&ctl, args] { return TakeOver(ctl, args->car, args->reason); };
    });
  }
  {
    auto args = std::make_shared<CarArgs>();
    auto* cmd = app.add_subcommand(
        "resync",
        "after OFF_PATH: CAR's robot stands on VERTEX (its last pose is within the radius); the "
        "ledger has it there alone, its other holds released, and tells the car (ResyncCar)");
    cmd->add_option("CAR", args->car, "the car, e.g. car-1")->required();
    cmd->add_option("VERTEX", args->vertex, "the vertex its robot stands on")->required();
    cmd->add_option("--reason", args->reason, "why; written to the audit log")->required();
    cmd->callback([&ctl, args] { ctl.action = [&ctl, args] { return Resync(ctl, *args); }; });
  }
  {
    auto args = std::make_shared<CarArgs>();
    auto* cmd = app.add_subcommand(
        "shutdown",
        "ordered shutdown of the lot: no new grants, moving cars stop at their next vertex, "
        "then every car shuts down and valet-server exits (Shutdown)");
    cmd->add_option("--reason", args->reason, "written to the audit log");
    cmd->callback([&ctl, args] {
      ctl.action = [&ctl, args] {
        return Shutdown(ctl, args->reason.empty() ? DefaultReason("shutdown") : args->reason);
      };
    });
  }
}

}  // namespace valet::ctl
