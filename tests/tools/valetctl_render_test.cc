// valetctl render: the SVG from a live server, from a database copy, and as
// the audit log says the lot was at a given time; each parsed back and
// counted against the lot (16 vertices, 16 edges for seed-16). The PNG: its
// signature and IHDR size (or, built without librsvg, the message naming it).
#include <fstream>
#include <sstream>

#include "tests/tools/ctl_fixture.h"
#include "tests/tools/png_check.h"
#include "tests/tools/xml_check.h"

namespace valet::testing {
namespace {

class RenderTest : public CtlTest {
 protected:
  std::string Read(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }

  // Parses the SVG and checks it against seed-16; returns its text.
  std::string CheckedSvg(const std::string& path) {
    const std::string svg = Read(path);
    const auto xml = CheckXml(svg);
    EXPECT_TRUE(xml.ok) << xml.error;
    EXPECT_EQ(xml.counts.count("circle") ? xml.counts.at("circle") : 0, 16) << "one per vertex";
    EXPECT_EQ(xml.counts.count("line") ? xml.counts.at("line") : 0, 16) << "one per edge";
    return svg;
  }

  static int Count(const std::string& text, const std::string& what) {
    int n = 0;
    for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
    return n;
  }
};

TEST_F(RenderTest, Live_DrawsStatesCarsAndTheGrantAhead) {
  auto car = CarWithGrant("car-1", {5, 6, 10, 13});
  ASSERT_CTL_OK(Ctl({"block", "9", "--reason", "puddle"}));
  const std::string file = dir_.File("live.svg");
  auto r = Ctl({"render", "--svg", file, "--format", "json"});
  ASSERT_CTL_OK(r);
  const auto summary = JsonLines(r.out).at(0);
  EXPECT_EQ(summary["vertices"], 16);
  EXPECT_EQ(summary["edges"], 16);
  EXPECT_EQ(summary["cars"], 1);
  EXPECT_EQ(summary["grants"], 1);

  const std::string svg = CheckedSvg(file);
  EXPECT_EQ(Count(svg, "<polyline"), 2) << "the grant and the legend's sample";
  EXPECT_NE(svg.find("vertex 5 (parking) at 20,40: occupied by car-1"), std::string::npos);
  EXPECT_NE(svg.find("vertex 6 (lane / intersection) at 40,40: reserved by car-1"),
            std::string::npos);
  EXPECT_NE(svg.find("vertex 9 (parking) at 20,60: blocked by #operator"), std::string::npos);
  EXPECT_NE(svg.find("vertex 16 (charging) at 80,80: free"), std::string::npos);
  EXPECT_NE(svg.find(">car-1 80% driving<"), std::string::npos);
  EXPECT_NE(svg.find("ahead 5,6,10,13"), std::string::npos);
  EXPECT_NE(svg.find("valet-server at " + address_), std::string::npos);
}

TEST_F(RenderTest, OfflineAndAtATime_ReplayTheAuditLog) {
  auto car = CarWithGrant("car-1", {5, 6, 10, 13});
  ASSERT_CTL_OK(Ctl({"block", "9", "--reason", "puddle"}));
  const auto blocked = JsonLines(Ctl({"audit", "--kind", "block", "--format", "json"}).out).at(0);
  ASSERT_CTL_OK(Ctl({"unblock", "9", "--reason", "dry"}));
  const auto unblocked =
      JsonLines(Ctl({"audit", "--kind", "unblock", "--format", "json"}).out).at(0);
  // --at takes rows with at_ms <= TIME: the two rows must be apart for the
  // block's time to show the block and not its end.
  ASSERT_LT(blocked["at"].get<std::string>(), unblocked["at"].get<std::string>());
  const std::string at = blocked["at"];

  // Live, in the past: 9 blocked; now: free.
  ASSERT_CTL_OK(Ctl({"render", "--svg", dir_.File("past.svg"), "--at", at}));
  EXPECT_NE(CheckedSvg(dir_.File("past.svg")).find("at 20,60: blocked by #operator"),
            std::string::npos);

  car.reset();
  StopServer();
  auto now = CtlBare({"render", "--db", db(), "--lot", lot_, "--svg", dir_.File("db.svg")});
  ASSERT_CTL_OK(now);
  const std::string current = CheckedSvg(dir_.File("db.svg"));
  EXPECT_NE(current.find("at 20,60: free"), std::string::npos);
  // car-1 was lost when its stream went with the server: its holds are quarantined.
  EXPECT_NE(current.find("vertex 5 (parking) at 20,40: quarantined by car-1"), std::string::npos)
      << current;
  EXPECT_NE(current.find(">car-1 battery ? lost<"), std::string::npos);

  auto past = CtlBare({"render", "--db", db(), "--svg", dir_.File("db-past.svg"), "--at", at,
                       "--format", "json"});
  ASSERT_CTL_OK(past);
  EXPECT_EQ(JsonLines(past.out).at(0)["grants"], 1);
  const std::string then = CheckedSvg(dir_.File("db-past.svg"));
  EXPECT_NE(then.find("at 20,60: blocked by #operator"), std::string::npos);
  EXPECT_NE(then.find("vertex 13 (charging) at 20,80: reserved by car-1"), std::string::npos);
  EXPECT_NE(then.find(">car-1 battery ?<"), std::string::npos);
  EXPECT_NE(then.find("audit log replayed through seq"), std::string::npos);
}

TEST_F(RenderTest, Png_LiveAndOfflineAreThePictureAtTheSizeAsked) {
  auto car = CarWithGrant("car-1", {5, 6, 10, 13});
  const std::string png = dir_.File("live.png");
  auto r = Ctl({"render", "--png", png, "--svg", dir_.File("live.svg"), "--format", "json"});
#ifndef VALETCTL_HAVE_RSVG
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.err.find("librsvg2-dev"), std::string::npos) << r.err;
  EXPECT_FALSE(std::ifstream(png).good()) << "nothing written";
#else
  ASSERT_CTL_OK(r);
  const auto summary = JsonLines(r.out).at(0);
  EXPECT_EQ(summary["png"], png);
  EXPECT_EQ(summary["vertices"], 16);
  CheckedSvg(dir_.File("live.svg"));
  const auto header = ReadPngHeader(png);
  ASSERT_TRUE(header.ok) << header.error;
  EXPECT_EQ(header.width, summary["png_width"].get<std::uint32_t>());
  EXPECT_EQ(header.height, summary["png_height"].get<std::uint32_t>());
  EXPECT_EQ(std::max(header.width, header.height), 1000u) << "the default size";

  car.reset();
  StopServer();
  const std::string small = dir_.File("db.png");
  auto offline = CtlBare({"render", "--db", db(), "--lot", lot_, "--png", small, "--png-size",
                          "400", "--format", "json"});
  ASSERT_CTL_OK(offline);
  EXPECT_TRUE(JsonLines(offline.out).at(0)["svg"].is_null()) << "no SVG asked, none written";
  const auto small_header = ReadPngHeader(small);
  ASSERT_TRUE(small_header.ok) << small_header.error;
  EXPECT_EQ(std::max(small_header.width, small_header.height), 400u);
  EXPECT_NEAR(static_cast<double>(small_header.width) / small_header.height,
              static_cast<double>(header.width) / header.height, 0.01)
      << "same aspect at both sizes";
#endif
}

TEST_F(RenderTest, NeitherSvgNorPng_IsAUsageErrorNamingBoth) {
  auto r = Ctl({"render"});
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.err.find("--svg FILE, --png FILE"), std::string::npos) << r.err;
}

TEST_F(RenderTest, Offline_WithTheWrongLotNamesTheVertexAndTheFix) {
  auto car = Car("car-1", 16);
  car.reset();
  StopServer();
  const std::string small = dir_.Write("small.graph", "2\n10;10\n20;10\n1;2\n2;1\n").string();
  const std::string lot = dir_.Write("small.toml", "graph = \"" + small + "\"\n").string();
  auto r = CtlBare({"render", "--db", db(), "--lot", lot, "--svg", dir_.File("x.svg")});
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.err.find("the ledger holds vertex 16"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--lot FILE"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace valet::testing
