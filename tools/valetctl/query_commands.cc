// Read-only views of the lot: lot, vertices, cars, grants, stats.
#include <optional>

#include "tools/valetctl/commands.h"
#include "tools/valetctl/proto_rows.h"

namespace valet::ctl {
namespace {

std::optional<v1::Role> ParseRoleFilter(const std::string& name) {
  if (name.empty()) return v1::ROLE_UNSPECIFIED;
  for (v1::Role r : {v1::ROLE_NONE, v1::ROLE_DROPOFF, v1::ROLE_PICKUP, v1::ROLE_CHARGING,
                     v1::ROLE_PARKING}) {
    if (RoleText(r) == name) return r;
  }
  return std::nullopt;
}

Outcome Lot(Ctl& ctl) {
  AdminClient client = ctl.Client();
  grpc::ClientContext context;
  client.Prepare(context);
  v1::GetLotReply reply;
  if (auto s = client.stub().GetLot(&context, {}, &reply); !s.ok()) return client.Failed("GetLot", s);
  PrintObject(ctl.format(), *ctl.out, LotColumns(), LotRecord(reply));
  return Outcome::Ok();
}

Outcome Vertices(Ctl& ctl, const std::string& role) {
  const auto only = ParseRoleFilter(role);
  if (!only) {
    return Outcome::Usage("--role " + role +
                          ": unknown role; use none, dropoff, pickup, charging or parking");
  }
  AdminClient client = ctl.Client();
  grpc::ClientContext context;
  client.Prepare(context);
  v1::ListVerticesRequest request;
  request.set_role(*only);
  v1::ListVerticesReply reply;
  if (auto s = client.stub().ListVertices(&context, request, &reply); !s.ok()) {
    return client.Failed("ListVertices", s);
  }
  Printer printer(ctl.format(), *ctl.out, VertexColumns());
  for (const auto& v : reply.vertices()) printer.Row(VertexRecord(v));
  printer.Finish();
  return Outcome::Ok();
}

Outcome Cars(Ctl& ctl) {
  AdminClient client = ctl.Client();
  grpc::ClientContext context;
  client.Prepare(context);
  v1::ListCarsReply reply;
  if (auto s = client.stub().ListCars(&context, {}, &reply); !s.ok()) {
    return client.Failed("ListCars", s);
  }
  Printer printer(ctl.format(), *ctl.out, CarColumns());
  for (const auto& c : reply.cars()) printer.Row(CarRecord(c));
  printer.Finish();
  return Outcome::Ok();
}

Outcome Grants(Ctl& ctl) {
  AdminClient client = ctl.Client();
  grpc::ClientContext context;
  client.Prepare(context);
  v1::ListGrantsReply reply;
  if (auto s = client.stub().ListGrants(&context, {}, &reply); !s.ok()) {
    return client.Failed("ListGrants", s);
  }
  Printer printer(ctl.format(), *ctl.out, GrantColumns());
  for (const auto& g : reply.grants()) printer.Row(GrantRecord(g));
  printer.Finish();
  return Outcome::Ok();
}

Outcome Stats(Ctl& ctl) {
  AdminClient client = ctl.Client();
  grpc::ClientContext context;
  client.Prepare(context);
  v1::GetStatsReply reply;
  if (auto s = client.stub().GetStats(&context, {}, &reply); !s.ok()) {
    return client.Failed("GetStats", s);
  }
  PrintObject(ctl.format(), *ctl.out, StatsColumns(), StatsRecord(reply));
  return Outcome::Ok();
}

}  // namespace

void AddQueryCommands(CLI::App& app, Ctl& ctl) {
  app.add_subcommand("lot", "the lot: name, size, roles and policy (GetLot)")
      ->callback([&ctl] { ctl.action = [&ctl] { return Lot(ctl); }; });

  auto* vertices = app.add_subcommand(
      "vertices", "every vertex with its role, position, state and holder (ListVertices)");
  auto role = std::make_shared<std::string>();
  vertices->add_option("--role", *role, "only vertices with this role")
      ->check(CLI::IsMember({"none", "dropoff", "pickup", "charging", "parking"}));
  vertices->callback([&ctl, role] { ctl.action = [&ctl, role] { return Vertices(ctl, *role); }; });

  app.add_subcommand("cars", "every car: state, vertex, battery, grant and holds (ListCars)")
      ->callback([&ctl] { ctl.action = [&ctl] { return Cars(ctl); }; });
  app.add_subcommand("grants", "the active grants and the part of each still ahead (ListGrants)")
      ->callback([&ctl] { ctl.action = [&ctl] { return Grants(ctl); }; });
  app.add_subcommand("stats", "the server's counters (GetStats)")
      ->callback([&ctl] { ctl.action = [&ctl] { return Stats(ctl); }; });
}

}  // namespace valet::ctl
