// render: the lot as an SVG picture (and, built with librsvg, a PNG of it),
// now or (--at) as the audit log says it was, from a live server or offline
// from a copy of its database (--db).
#include <fstream>
#include <memory>

#include "server/lot/lot_file.h"
#include "tools/valetctl/commands.h"
#include "tools/valetctl/db_snapshot.h"
#include "tools/valetctl/lot_scene.h"
#include "tools/valetctl/png_render.h"
#include "tools/valetctl/proto_rows.h"
#include "tools/valetctl/server_scene.h"
#include "tools/valetctl/svg_render.h"
#include "tools/valetctl/time_text.h"

namespace valet::ctl {
namespace {

struct RenderArgs {
  std::string svg;
  std::string png;
  int png_px = kDefaultPngSizePx;
  std::string db;
  std::string lot = std::string(VALET_SOURCE_DIR) + "/lots/seed-16.toml";
  std::string at;
};

void NoteViolations(Ctl& ctl, const std::optional<std::string>& violation) {
  if (!violation) return;
  *ctl.err << "valetctl: " << *violation
           << "; the picture shows the replay; check it with valetctl audit verify --db FILE\n";
}

Result<Scene> FromDatabase(Ctl& ctl, const RenderArgs& a, const std::optional<std::int64_t>& at) {
  VALET_ASSIGN_OR_RETURN(auto lot, LoadLotFile(a.lot));
  VALET_ASSIGN_OR_RETURN(auto snap, DbSnapshot::Take(a.db));
  VALET_ASSIGN_OR_RETURN(auto source, snap->OpenAudit());
  PastState past;
  AuditQuery q;
  if (at) q.until_ms = *at + 1;
  VALET_RETURN_IF_ERROR(source->ReadAudit(q, [&](const AuditRecord& row) {
    past.Feed(row);
    return true;
  }));
  std::vector<HoldRecord> holds;
  if (at) {
    NoteViolations(ctl, FirstViolation(past));
    holds = past.Holds();
  } else {
    VALET_ASSIGN_OR_RETURN(auto table, source->ReadHolds());
    holds = std::move(table);
  }
  auto scene = WithHolds(GeometryOf(lot), holds, past.grants);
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
    auto got = SceneOfServer(client, at, &failed);
    if (!failed.ok()) return failed;
    if (!got.ok()) return Outcome::Refused(got.status().message());
    NoteViolations(ctl, got->violation);
    scene = std::move(got->scene);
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
