// render: the lot as an SVG picture (and, built with librsvg, a PNG of it),
// now or (--at) as the audit log says it was, from a live server or offline
// from a copy of its database (--db).
#include <fstream>
#include <memory>

#include "server/ledger/audit_replay.h"
#include "server/lot/lot_file.h"
#include "tools/valetctl/commands.h"
#include "tools/valetctl/db_snapshot.h"
#include "tools/valetctl/lot_scene.h"
#include "tools/valetctl/png_render.h"
#include "tools/valetctl/proto_rows.h"
#include "tools/valetctl/svg_render.h"
#include "tools/valetctl/time_text.h"

namespace valet::ctl {
namespace {

// The most rows one QueryAudit call may return (the server's limit).
constexpr int kAuditPage = 100000;

struct RenderArgs {
  std::string svg;
  std::string png;
  int png_px = kDefaultPngSizePx;
  std::string db;
  std::string lot = std::string(VALET_SOURCE_DIR) + "/lots/seed-16.toml";
  std::string at;
};

// Replays rows up to a time and remembers the grants' paths on the way.
struct PastState {
  AuditReplay replay;
  GrantPaths grants;
  AuditSeq last_seq = 0;
  void Feed(const AuditRecord& row) {
    replay.Feed(row);
    grants.Feed(row);
    last_seq = row.seq;
  }
  std::vector<HoldRecord> Holds() const {
    std::vector<HoldRecord> out;
    for (const auto& [v, h] : replay.holds()) out.push_back(h);
    return out;
  }
};

std::string AsOf(std::int64_t at_ms, const PastState& past) {
  return "as of " + LocalHumanTime(at_ms) + " (audit log replayed through seq " +
         std::to_string(past.last_seq) + ")";
}

void NoteViolations(Ctl& ctl, const PastState& past) {
  if (past.replay.violations().empty()) return;
  *ctl.err << "valetctl: the audit log does not replay cleanly (first at seq "
           << past.replay.violations().front().seq << ": " << past.replay.violations().front().what
           << "); the picture shows the replay; check it with valetctl audit verify --db FILE\n";
}

Result<Scene> FromServer(Ctl& ctl, AdminClient& client, const std::optional<std::int64_t>& at,
                         Outcome* failed) {
  v1::GetLotReply lot;
  v1::ListVerticesReply vertices;
  {
    grpc::ClientContext c;
    client.Prepare(c);
    if (auto s = client.stub().GetLot(&c, {}, &lot); !s.ok()) {
      *failed = client.Failed("GetLot", s);
      return Status::Cancelled("");
    }
  }
  {
    grpc::ClientContext c;
    client.Prepare(c);
    if (auto s = client.stub().ListVertices(&c, {}, &vertices); !s.ok()) {
      *failed = client.Failed("ListVertices", s);
      return Status::Cancelled("");
    }
  }
  if (!at) {
    v1::ListCarsReply cars;
    v1::ListGrantsReply grants;
    {
      grpc::ClientContext c;
      client.Prepare(c);
      if (auto s = client.stub().ListCars(&c, {}, &cars); !s.ok()) {
        *failed = client.Failed("ListCars", s);
        return Status::Cancelled("");
      }
    }
    {
      grpc::ClientContext c;
      client.Prepare(c);
      if (auto s = client.stub().ListGrants(&c, {}, &grants); !s.ok()) {
        *failed = client.Failed("ListGrants", s);
        return Status::Cancelled("");
      }
    }
    Scene scene = SceneFromServer(lot, vertices, cars, grants);
    scene.when = "now (" + LocalHumanTime(NowMs()) + ")";
    return scene;
  }
  PastState past;
  while (true) {
    grpc::ClientContext c;
    client.Prepare(c);
    v1::QueryAuditRequest request;
    request.set_until_ms(*at + 1);  // rows with at_ms <= at
    request.set_after_seq(past.last_seq);
    request.set_limit(kAuditPage);
    auto reader = client.stub().QueryAudit(&c, request);
    v1::AuditEvent e;
    int rows = 0;
    while (reader->Read(&e)) {
      past.Feed(FromProto(e));
      ++rows;
    }
    if (auto s = reader->Finish(); !s.ok()) {
      *failed = client.Failed("QueryAudit", s);
      return Status::Cancelled("");
    }
    if (rows < kAuditPage) break;
  }
  NoteViolations(ctl, past);
  auto scene = WithHolds(GeometryOf(lot, vertices), past.Holds(), past.grants);
  if (scene.ok()) scene->when = AsOf(*at, past);
  return scene;
}

Result<Scene> FromDatabase(Ctl& ctl, const RenderArgs& a, const std::optional<std::int64_t>& at) {
  auto lot = LoadLotFile(a.lot);
  if (!lot.ok()) return lot.status();
  auto snap = DbSnapshot::Take(a.db);
  if (!snap.ok()) return snap.status();
  auto source = (*snap)->OpenAudit();
  if (!source.ok()) return source.status();
  PastState past;
  AuditQuery q;
  if (at) q.until_ms = *at + 1;
  VALET_RETURN_IF_ERROR((*source)->ReadAudit(q, [&](const AuditRecord& row) {
    past.Feed(row);
    return true;
  }));
  std::vector<HoldRecord> holds;
  if (at) {
    NoteViolations(ctl, past);
    holds = past.Holds();
  } else {
    auto table = (*source)->ReadHolds();
    if (!table.ok()) return table.status();
    holds = std::move(*table);
  }
  auto scene = WithHolds(GeometryOf(*lot), holds, past.grants);
  if (!scene.ok()) return scene;
  scene->when = at ? AsOf(*at, past)
                   : "as committed (audit log through seq " + std::to_string(past.last_seq) +
                         "; battery not stored offline)";
  return scene;
}

Outcome Render(Ctl& ctl, const RenderArgs& a) {
  if (a.svg.empty() && a.png.empty()) {
    return Outcome::Usage("render needs a file to write: --svg FILE, --png FILE, or both");
  }
  if (!a.png.empty() && !PngAvailable()) {
    return Outcome::Usage("--png: this valetctl was built without librsvg; install Debian's "
                          "librsvg2-dev (apt-get install librsvg2-dev) and rebuild, or use "
                          "--svg FILE");
  }
  std::optional<std::int64_t> at;
  if (!a.at.empty()) {
    auto t = ParseTimePoint(a.at, NowMs());
    if (!t.ok()) return Outcome::Usage("--at: " + t.status().message());
    at = *t;
  }
  Scene scene;
  if (a.db.empty()) {
    AdminClient client = ctl.Client();
    Outcome failed;
    auto got = FromServer(ctl, client, at, &failed);
    if (!failed.ok()) return failed;
    if (!got.ok()) return Outcome::Refused(got.status().message());
    scene = std::move(*got);
    scene.source = "valet-server at " + client.address();
  } else {
    auto got = FromDatabase(ctl, a, at);
    if (!got.ok()) return Outcome::Usage(got.status().message());
    scene = std::move(*got);
    scene.source = "database " + a.db;
  }
  const std::string svg = RenderSvg(scene);
  if (!a.svg.empty()) {
    std::ofstream out(a.svg, std::ios::binary | std::ios::trunc);
    out << svg;
    out.close();
    if (!out) {
      return Outcome::Usage("cannot write " + a.svg + "; is its directory there and writable?");
    }
  }
  std::vector<Column> columns = {{"svg"}, {"vertices"}, {"edges"}, {"cars"}, {"grants"}, {"when"}};
  std::vector<Cell> cells = {a.svg.empty() ? Cell::Null() : Cell::Str(a.svg),
                             Cell::Int(static_cast<std::int64_t>(scene.vertices.size())),
                             Cell::Int(static_cast<std::int64_t>(scene.edges.size())),
                             Cell::Int(static_cast<std::int64_t>(scene.cars.size())),
                             Cell::Int(static_cast<std::int64_t>(scene.paths.size())),
                             Cell::Str(scene.when)};
  if (!a.png.empty()) {
    auto png = WritePng(svg, a.png, a.png_px);
    if (!png.ok()) return Outcome::Usage("--png: " + png.status().message());
    columns.insert(columns.begin() + 1, {{"png"}, {"png_width"}, {"png_height"}});
    cells.insert(cells.begin() + 1,
                 {Cell::Str(a.png), Cell::Int(png->width_px), Cell::Int(png->height_px)});
  }
  PrintObject(ctl.format(), *ctl.out, columns, cells);
  return Outcome::Ok();
}

}  // namespace

void AddRenderCommand(CLI::App& app, Ctl& ctl) {
  auto args = std::make_shared<RenderArgs>();
  auto* cmd = app.add_subcommand(
      "render", "draw the lot to scale as SVG or PNG: vertex states, roles, cars, grants ahead");
  cmd->add_option("--svg", args->svg, "the SVG file to write");
  cmd->add_option("--png", args->png,
                  PngAvailable() ? "the PNG file to write (the same picture, via librsvg)"
                                 : "the PNG file to write (needs a valetctl built with librsvg2-dev)");
  cmd->add_option("--png-size", args->png_px, "the PNG's longer side in pixels")
      ->check(CLI::Range(16, 8000))
      ->capture_default_str();
  cmd->add_option("--db", args->db, "draw from a copy of this SQLite file (or this postgresql:// database) instead of the server");
  cmd->add_option("--lot", args->lot, "the lot file the server ran with (with --db)")
      ->capture_default_str();
  cmd->add_option("--at", args->at,
                  "draw the lot as it was then, replaying the audit log: RFC 3339 or ago (15m)");
  cmd->callback([&ctl, args] { ctl.action = [&ctl, args] { return Render(ctl, *args); }; });
}

}  // namespace valet::ctl
