// valetctl's pure parts: times, the three output formats, the scene built
// from ledger records, and the SVG (checked with the XML checker).
#include <gtest/gtest.h>

#include <sqlite3.h>

#include <cstdlib>
#include <ctime>
#include <optional>
#include <sstream>

#include "server/lot/lot_file.h"
#include "tests/support/temp_dir.h"
#include "tests/tools/png_check.h"
#include "tests/tools/xml_check.h"
#include "tools/valetctl/db_snapshot.h"
#include "tools/valetctl/lot_scene.h"
#include "tools/valetctl/output.h"
#include "tools/valetctl/png_render.h"
#include "tools/valetctl/svg_render.h"
#include "tools/valetctl/time_text.h"

namespace valet::ctl {
namespace {

constexpr std::int64_t kNow = 1'741'091'696'789;  // 2025-03-04T12:34:56.789Z

TEST(TimeText, Rfc3339RoundTripsAndHonoursOffsets) {
  EXPECT_EQ(Rfc3339Utc(kNow), "2025-03-04T12:34:56.789Z");
  auto t = ParseTimePoint("2025-03-04T12:34:56.789Z", 0);
  ASSERT_TRUE(t.ok()) << t.status().ToString();
  EXPECT_EQ(*t, kNow);
  auto plus = ParseTimePoint("2025-03-04T13:34:56.789+01:00", 0);
  ASSERT_TRUE(plus.ok());
  EXPECT_EQ(*plus, kNow);
  auto minus = ParseTimePoint("2025-03-04 10:04:56.789-02:30", 0);
  ASSERT_TRUE(minus.ok());
  EXPECT_EQ(*minus, kNow);
  auto whole = ParseTimePoint("2025-03-04T12:34:56Z", 0);
  ASSERT_TRUE(whole.ok());
  EXPECT_EQ(*whole, kNow - 789);
}

TEST(TimeText, RelativeTimesCountBackFromNow) {
  EXPECT_EQ(*ParseTimePoint("15m", kNow), kNow - 15 * 60'000);
  EXPECT_EQ(*ParseTimePoint("2h", kNow), kNow - 2 * 3'600'000);
  EXPECT_EQ(*ParseTimePoint("1h30m", kNow), kNow - 90 * 60'000);
  EXPECT_EQ(*ParseTimePoint("250ms", kNow), kNow - 250);
  EXPECT_EQ(*ParseTimePoint("1d", kNow), kNow - 86'400'000);
}

TEST(TimeText, RefusesWhatIsNotATimeAndSaysWhatIs) {
  for (const char* bad : {"", "yesterday", "15", "15x", "2025-03-04T12:34:56", "2025-13-04T00:00:00Z",
                          "2025-03-04T12:34:56Zjunk", "m15"}) {
    auto t = ParseTimePoint(bad, kNow);
    ASSERT_FALSE(t.ok()) << bad;
    EXPECT_NE(t.status().message().find("RFC 3339"), std::string::npos) << t.status().message();
  }
}

// Sets TZ for one test and puts the old value back.
class ScopedTimeZone {
 public:
  explicit ScopedTimeZone(const char* tz) {
    if (const char* old = std::getenv("TZ")) old_ = old;
    setenv("TZ", tz, 1);
    tzset();
  }
  ~ScopedTimeZone() {
    if (old_) setenv("TZ", old_->c_str(), 1); else unsetenv("TZ");
    tzset();
  }

 private:
  std::optional<std::string> old_;
};

TEST(TimeText, LocalHumanTimeIsInTheLocalZoneWithMilliseconds) {
  {
    ScopedTimeZone utc("UTC");
    EXPECT_EQ(LocalHumanTime(kNow), "2025-03-04 12:34:56.789 UTC");
  }
  {
    ScopedTimeZone cet("CET-1");
    EXPECT_EQ(LocalHumanTime(kNow), "2025-03-04 13:34:56.789 CET");
  }
}

std::vector<Column> Cols() { return {{"id"}, {"name"}, {"secret", false}, {"path"}}; }

TEST(Output, TableAlignsColumnsAndHidesWideOnes) {
  std::ostringstream out;
  Printer p(Format::kTable, out, Cols());
  p.Row({Cell::Int(1), Cell::Str("a"), Cell::Str("x"), Cell::Ids({1, 6, 10})});
  p.Row({Cell::Int(22), Cell::Str("longer name"), Cell::Str("y"), Cell::Ids({})});
  p.Finish();
  EXPECT_EQ(out.str(),
            "ID  NAME         PATH\n"
            "1   a            1,6,10\n"
            "22  longer name  -\n");
}

TEST(Output, JsonIsOneObjectPerLineInColumnOrder) {
  std::ostringstream out;
  Printer p(Format::kJson, out, Cols());
  p.Row({Cell::Int(1), Cell::Str("a \"q\""), Cell::Str("x"), Cell::Ids({1, 6})});
  p.Row({Cell::Int(2), Cell::Null(), Cell::Str("y"), Cell::Ids({})});
  p.Finish();
  EXPECT_EQ(out.str(),
            "{\"id\":1,\"name\":\"a \\\"q\\\"\",\"secret\":\"x\",\"path\":[1,6]}\n"
            "{\"id\":2,\"name\":null,\"secret\":\"y\",\"path\":[]}\n");
}

TEST(Output, CsvHasAHeaderAndQuotesWhatNeedsIt) {
  std::ostringstream out;
  Printer p(Format::kCsv, out, Cols());
  p.Row({Cell::Int(1), Cell::Str("say \"hi\", then go"), Cell::Str("x"), Cell::Ids({1, 6})});
  p.Row({Cell::Int(2), Cell::Null(), Cell::Str("y"), Cell::Ids({7})});
  EXPECT_EQ(out.str(),
            "id,name,secret,path\n"
            "1,\"say \"\"hi\"\", then go\",x,\"1,6\"\n"
            "2,,y,7\n");
}

TEST(Output, TimesAreLocalForPeopleAndUtcForMachines) {
  std::ostringstream table, json;
  PrintObject(Format::kTable, table, {{"at"}}, {Cell::Time(kNow)});
  PrintObject(Format::kJson, json, {{"at"}}, {Cell::Time(kNow)});
  EXPECT_EQ(table.str(), "at  " + LocalHumanTime(kNow) + "\n");
  EXPECT_EQ(json.str(), "{\"at\":\"2025-03-04T12:34:56.789Z\"}\n");
}

TEST(LotScene, RemainingPathStartsWhereTheCarIs) {
  EXPECT_EQ(RemainingPath({1, 6, 10, 13}, {6, 10, 13}), (std::vector<std::int32_t>{1, 6, 10, 13}));
  EXPECT_EQ(RemainingPath({1, 6, 10, 13}, {10, 13}), (std::vector<std::int32_t>{6, 10, 13}));
  EXPECT_TRUE(RemainingPath({1, 6, 10, 13}, {}).empty());
}

AuditRecord Row(AuditSeq seq, std::string kind, GrantId grant, std::string detail) {
  AuditRecord row;
  row.seq = seq;
  row.kind = ParseAuditKind(kind).value();  // throws (fails the test) on a typo
  row.car_id = "car-1";
  row.grant_id = grant;
  row.detail = std::move(detail);
  return row;
}

TEST(LotScene, GrantPathsFollowGrantAndStopRows) {
  GrantPaths g;
  g.Feed(Row(1, "grant", 7, "path=1,6,10,13"));
  g.Feed(Row(2, "release", 7, "path=9"));
  ASSERT_EQ(g.grants().count(7), 1u);
  EXPECT_EQ(g.grants().at(7).path, (std::vector<VertexId>{1, 6, 10, 13}));
  g.Feed(Row(3, "stop", 7, "path=1,6 reason=shutdown"));
  EXPECT_EQ(g.grants().at(7).path, (std::vector<VertexId>{1, 6}));
}

Lot SeedLot() {
  auto lot = LoadLotFile(std::string(VALET_SOURCE_DIR) + "/lots/seed-16.toml");
  EXPECT_TRUE(lot.ok()) << lot.status().ToString();
  return std::move(lot).value();
}

TEST(LotScene, HoldsColourVerticesPlaceCarsAndKeepTheGrantAhead) {
  GrantPaths grants;
  grants.Feed(Row(2, "grant", 1, "path=1,6,10,13"));
  const std::vector<HoldRecord> holds = {
      {1, "car-1", HoldKind::kOccupied, 1, 2}, {6, "car-1", HoldKind::kReserved, 1, 2},
      {10, "car-1", HoldKind::kReserved, 1, 2}, {13, "car-1", HoldKind::kReserved, 1, 2},
      {9, "#operator", HoldKind::kBlocked, std::nullopt, 3}};
  auto scene = WithHolds(GeometryOf(SeedLot()), holds, grants);
  ASSERT_TRUE(scene.ok()) << scene.status().ToString();
  EXPECT_EQ(scene->vertices[0].state, "occupied");
  EXPECT_EQ(scene->vertices[8].state, "blocked");
  EXPECT_EQ(scene->vertices[1].state, "free");
  ASSERT_EQ(scene->cars.size(), 1u);
  EXPECT_EQ(scene->cars[0].vertex, 1);
  ASSERT_EQ(scene->paths.size(), 1u);
  EXPECT_EQ(scene->paths[0].vertices, (std::vector<std::int32_t>{1, 6, 10, 13}));
}

TEST(LotScene, AHoldOnAVertexTheLotLacksNamesIt) {
  auto scene = WithHolds(GeometryOf(SeedLot()), {{40, "car-1", HoldKind::kOccupied, {}, 1}}, {});
  ASSERT_FALSE(scene.ok());
  EXPECT_NE(scene.status().message().find("vertex 40"), std::string::npos);
  EXPECT_NE(scene.status().message().find("--lot"), std::string::npos);
}

TEST(SvgRender, IsWellFormedWithOneCircleAVertexAndOneLineAnEdge) {
  Scene scene = GeometryOf(SeedLot());
  scene.source = "test <&> source";
  scene.when = "now";
  scene.cars.push_back(SceneCar{"car-1", 1, 0.8, "driving"});
  scene.paths.push_back(ScenePath{1, "car-1", {1, 6, 10, 13}});
  const std::string svg = RenderSvg(scene);
  const auto xml = valet::testing::CheckXml(svg);
  ASSERT_TRUE(xml.ok) << xml.error;
  EXPECT_EQ(xml.counts.at("svg"), 1);
  EXPECT_EQ(xml.counts.at("circle"), 16);
  EXPECT_EQ(xml.counts.at("line"), 16);
  EXPECT_EQ(xml.counts.at("polyline"), 2);  // the grant and the legend's sample
  EXPECT_NE(svg.find("test &lt;&amp;&gt; source"), std::string::npos);
  EXPECT_NE(svg.find(">car-1 80% driving<"), std::string::npos);
  EXPECT_NE(svg.find("Legend"), std::string::npos);
}

TEST(SvgRender, DrawsACarAtItsPoseWithItsHeadingStaleFadedAndWhatAWaiterWaitsFor) {
  Scene scene = GeometryOf(SeedLot());
  SceneCar moving{"car-1", 1, 0.8, "driving"};
  moving.pose = ScenePose{30, 20, 0};  // halfway from 1 (20,20) to 2 (40,20), heading +x
  SceneCar waiting{"car-2", 13, 0.5, "waiting"};
  waiting.waiting = "→ 10: vertex 10 reserved by car-1";
  waiting.stale = true;
  scene.cars = {moving, waiting};
  const std::string svg = RenderSvg(scene);
  const auto xml = valet::testing::CheckXml(svg);
  ASSERT_TRUE(xml.ok) << xml.error;
  EXPECT_EQ(xml.counts.at("circle"), 16) << "cars add no circle";
  EXPECT_EQ(xml.counts.at("polygon"), 1) << "one arrow: only car-1 has a pose";
  // 800 px for 100 units from x=50: x=30 is drawn at 290; y=20 at 80+80*8 = 720.
  EXPECT_NE(svg.find(R"(data-car="car-1" data-state="driving" data-x="290.0" data-y="720.0")"),
            std::string::npos);
  EXPECT_NE(svg.find(R"(<g class="car stale" data-car="car-2")"), std::string::npos);
  EXPECT_NE(svg.find(">car-2 50% waiting stale<"), std::string::npos);
  EXPECT_NE(svg.find(">→ 10: vertex 10 reserved by car-1<"), std::string::npos);
  EXPECT_NE(svg.find(R"(data-vertex="9" data-state="free")"), std::string::npos);
}

TEST(LotScene, FromServerTakesThePoseAndMarksASilentCarStale) {
  v1::GetLotReply lot;
  lot.set_name("seed-16");
  lot.mutable_policy()->set_heartbeat_timeout_s(3);
  v1::ListVerticesReply vertices;
  for (int id : {1, 2}) {
    auto* v = vertices.add_vertices();
    v->set_vertex_id(id);
    v->set_x(20.0 * id);
    v->set_y(20);
  }
  v1::ListCarsReply cars;
  auto* fresh = cars.add_cars();
  fresh->set_car_id("car-1");
  fresh->set_state(v1::CAR_DRIVING);
  fresh->set_vertex_id(1);
  fresh->set_last_report_ms(10'000);
  fresh->mutable_pose()->set_x(30);
  fresh->mutable_pose()->set_y(20);
  auto* silent = cars.add_cars();
  silent->set_car_id("car-2");
  silent->set_state(v1::CAR_IDLE);
  silent->set_vertex_id(2);
  silent->set_last_report_ms(10'000 - 1'600);  // more than half of 3 s ago
  const Scene scene = SceneFromServer(lot, vertices, cars, {}, 10'000);
  ASSERT_EQ(scene.cars.size(), 2u);
  ASSERT_TRUE(scene.cars[0].pose.has_value());
  EXPECT_DOUBLE_EQ(scene.cars[0].pose->x, 30);
  EXPECT_FALSE(scene.cars[0].stale);
  EXPECT_FALSE(scene.cars[1].pose.has_value());
  EXPECT_TRUE(scene.cars[1].stale);
  EXPECT_FALSE(SceneFromServer(lot, vertices, cars, {}).cars[1].stale) << "no now: nothing judged";
}

TEST(SvgRender, FlipsYSoTheEntranceRowIsAtTheBottom) {
  const std::string svg = RenderSvg(GeometryOf(SeedLot()));
  // Vertex 1 is at y=20, vertex 13 at y=80: 13 must be drawn higher (smaller SVG y).
  auto cy_of = [&](int id) {
    const std::string key = "<title>vertex " + std::to_string(id) + " ";
    const auto title = svg.find(key);
    EXPECT_NE(title, std::string::npos);
    const auto circle = svg.rfind("<circle", title);
    const auto cy = svg.find("cy=\"", circle) + 4;
    return std::stod(svg.substr(cy, svg.find('"', cy) - cy));
  };
  EXPECT_GT(cy_of(1), cy_of(13));
}

TEST(SvgRender, TheCheckerRefusesBrokenXml) {
  EXPECT_FALSE(valet::testing::CheckXml("<svg><circle></svg>").ok);
  EXPECT_FALSE(valet::testing::CheckXml("<svg a=\"1\" a=\"2\"/>").ok);
  EXPECT_FALSE(valet::testing::CheckXml("<svg>&bogus;</svg>").ok);
  EXPECT_FALSE(valet::testing::CheckXml("<svg/><svg/>").ok);
  EXPECT_TRUE(valet::testing::CheckXml("<?xml version=\"1.0\"?>\n<svg><g>&amp;</g></svg>\n").ok);
}

// The <svg> element's width or height attribute, in px.
double SvgAttribute(const std::string& svg, const std::string& name) {
  const auto root = svg.find("<svg ");
  const auto at = svg.find(" " + name + "=\"", root) + name.size() + 3;
  return std::stod(svg.substr(at, svg.find('"', at) - at));
}

TEST(PngRender, WritesAPngWhoseLongerSideIsTheSizeAskedWithTheSvgsAspect) {
  if (!PngAvailable()) GTEST_SKIP() << "valetctl built without librsvg (librsvg2-dev)";
  valet::testing::TempDir dir;
  Scene scene = GeometryOf(SeedLot());
  scene.cars.push_back(SceneCar{"car-1", 1, 0.8, "driving"});
  const std::string svg = RenderSvg(scene);
  const std::string file = dir.File("lot.png");
  auto size = WritePng(svg, file);
  ASSERT_TRUE(size.ok()) << size.status().ToString();

  const auto png = valet::testing::ReadPngHeader(file);
  ASSERT_TRUE(png.ok) << png.error;
  EXPECT_EQ(static_cast<int>(png.width), size->width_px);
  EXPECT_EQ(static_cast<int>(png.height), size->height_px);
  EXPECT_EQ(std::max(png.width, png.height), static_cast<std::uint32_t>(kDefaultPngSizePx));
  const double svg_aspect = SvgAttribute(svg, "width") / SvgAttribute(svg, "height");
  EXPECT_NEAR(static_cast<double>(png.width) / png.height, svg_aspect, 0.01);

  auto small = WritePng(svg, dir.File("small.png"), 200);
  ASSERT_TRUE(small.ok()) << small.status().ToString();
  EXPECT_EQ(std::max(valet::testing::ReadPngHeader(dir.File("small.png")).width,
                     valet::testing::ReadPngHeader(dir.File("small.png")).height),
            200u);
}

TEST(PngRender, RefusesABadSizeBrokenSvgAndAnUnwritableFile) {
  if (!PngAvailable()) GTEST_SKIP() << "valetctl built without librsvg (librsvg2-dev)";
  valet::testing::TempDir dir;
  const std::string svg = RenderSvg(GeometryOf(SeedLot()));
  EXPECT_EQ(WritePng(svg, dir.File("x.png"), 5).status().code(), Code::kInvalidArgument);
  auto broken = WritePng("<svg><circle></svg>", dir.File("x.png"));
  EXPECT_EQ(broken.status().code(), Code::kInvalidArgument);
  EXPECT_NE(broken.status().message().find("librsvg"), std::string::npos);
  auto unwritable = WritePng(svg, dir.File("no-such-dir/x.png"));
  ASSERT_FALSE(unwritable.ok());
  EXPECT_NE(unwritable.status().message().find("no-such-dir/x.png"), std::string::npos)
      << unwritable.status().message();
}

TEST(DbSnapshot, AMissingDatabaseIsNamedWithTheFix) {
  valet::testing::TempDir dir;
  auto snap = DbSnapshot::Take(dir.File("nope.db"));
  ASSERT_FALSE(snap.ok());
  EXPECT_EQ(snap.status().code(), Code::kNotFound);
  EXPECT_NE(snap.status().message().find("nope.db"), std::string::npos);
  EXPECT_NE(snap.status().message().find("valet-server --db"), std::string::npos);
}

TEST(DbSnapshot, AFileThatIsNotADatabaseIsRefused) {
  valet::testing::TempDir dir;
  const auto file = dir.Write("junk.db", std::string(8192, 'x'));
  auto snap = DbSnapshot::Take(file);
  ASSERT_FALSE(snap.ok());
  EXPECT_NE(snap.status().message().find("junk.db"), std::string::npos) << snap.status().message();
}

TEST(DbSnapshot, AnSqliteFileThatIsNotAValetDatabaseIsNamed) {
  valet::testing::TempDir dir;
  const std::string file = dir.File("other.db");
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(file.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "CREATE TABLE t (x)", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(db);
  auto snap = DbSnapshot::Take(file);
  ASSERT_TRUE(snap.ok()) << snap.status().ToString();
  auto source = (*snap)->OpenAudit();
  ASSERT_FALSE(source.ok());
  EXPECT_EQ(source.status().message(), file + " is not a Valet database (schema version 0)");
}

}  // namespace
}  // namespace valet::ctl
