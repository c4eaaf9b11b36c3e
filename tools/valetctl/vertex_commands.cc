// Operator overrides of the ledger: block, unblock, force-release a vertex.
#include <memory>

#include "tools/valetctl/commands.h"

namespace valet::ctl {
namespace {

struct VertexArgs {
  int vertex = 0;
  std::string reason;
};

Outcome Block(Ctl& ctl, const VertexArgs& a) {
  AdminClient client = ctl.Client();
  grpc::ClientContext context;
  client.Prepare(context);
  v1::BlockVertexRequest request;
  request.set_vertex_id(a.vertex);
  request.set_reason(a.reason);
  v1::BlockVertexReply reply;
  if (auto s = client.stub().BlockVertex(&context, request, &reply); !s.ok()) {
    return client.Failed("BlockVertex", s);
  }
  PrintObject(ctl.format(), *ctl.out, {{"vertex"}, {"state"}, {"reason"}},
              {Cell::Int(a.vertex), Cell::Str("blocked"), Cell::Str(a.reason)});
  return Outcome::Ok();
}

Outcome Unblock(Ctl& ctl, const VertexArgs& a) {
  AdminClient client = ctl.Client();
  grpc::ClientContext context;
  client.Prepare(context);
  v1::UnblockVertexRequest request;
  request.set_vertex_id(a.vertex);
  request.set_reason(a.reason);
  v1::UnblockVertexReply reply;
  if (auto s = client.stub().UnblockVertex(&context, request, &reply); !s.ok()) {
    return client.Failed("UnblockVertex", s);
  }
  PrintObject(ctl.format(), *ctl.out, {{"vertex"}, {"state"}, {"reason"}},
              {Cell::Int(a.vertex), Cell::Str("free"), Cell::Str(a.reason)});
  return Outcome::Ok();
}

Outcome Release(Ctl& ctl, const VertexArgs& a) {
  AdminClient client = ctl.Client();
  grpc::ClientContext context;
  client.Prepare(context);
  v1::ForceReleaseRequest request;
  request.set_vertex_id(a.vertex);
  request.set_reason(a.reason);
  v1::ForceReleaseReply reply;
  if (auto s = client.stub().ForceRelease(&context, request, &reply); !s.ok()) {
    return client.Failed("ForceRelease", s);
  }
  PrintObject(ctl.format(), *ctl.out, {{"vertex"}, {"was_holder"}, {"reason"}},
              {Cell::Int(a.vertex), Cell::StrOrNull(reply.was_holder()), Cell::Str(a.reason)});
  return Outcome::Ok();
}

}  // namespace

void AddVertexCommands(CLI::App& app, Ctl& ctl) {
  {
    auto args = std::make_shared<VertexArgs>();
    auto* cmd = app.add_subcommand("block", "take a free vertex out of service (BlockVertex)");
    cmd->add_option("VERTEX", args->vertex, "the vertex id")->required();
    cmd->add_option("--reason", args->reason, "why; written to the audit log")->required();
    cmd->callback([&ctl, args] { ctl.action = [&ctl, args] { return Block(ctl, *args); }; });
  }
  {
    auto args = std::make_shared<VertexArgs>();
    auto* cmd = app.add_subcommand("unblock", "put a blocked vertex back into service (UnblockVertex)");
    cmd->add_option("VERTEX", args->vertex, "the vertex id")->required();
    cmd->add_option("--reason", args->reason, "written to the audit log");
    cmd->callback([&ctl, args] {
      ctl.action = [&ctl, args] {
        VertexArgs a = *args;
        if (a.reason.empty()) a.reason = DefaultReason("unblock");
        return Unblock(ctl, a);
      };
    });
  }
  {
    auto args = std::make_shared<VertexArgs>();
    auto* cmd = app.add_subcommand(
        "release",
        "free a blocked vertex, or a quarantined one (a lost car's, or left in doubt) once no "
        "robot stands there; a connected car's vertex is refused (ForceRelease)");
    cmd->add_option("VERTEX", args->vertex, "the vertex id")->required();
    cmd->add_option("--reason", args->reason, "why; written to the audit log")->required();
    cmd->callback([&ctl, args] { ctl.action = [&ctl, args] { return Release(ctl, *args); }; });
  }
}

}  // namespace valet::ctl
