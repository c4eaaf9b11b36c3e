// The dashboard in a real browser (issue 18): valet-sim, valet-server (with
// an operator token) and three valet-car processes on seed-16, then
// `valetctl dashboard`, then tests/browser/dashboard_test.mjs driving
// Debian's chromium headless through puppeteer-core. The script checks the
// page (16 vertices, 3 car markers, a sent car's marker moving to its
// target, a vertex blocked by clicking it, pause stopping a driving car, an
// audit search, a read-only page refused with the server's message); this
// test then checks valet-server and valet-sim agree.
//
// A machine without chromium, node or the script's node_modules fails here
// naming scripts/install-deps: the test never skips.
#include <filesystem>

#include "tests/e2e/lot_harness.h"

namespace valet::testing {
namespace {

const std::string kToken = "dashboard-browser-token-5e1c";

std::string OutDir() {
  // ctest runs each test in the build's test folder; the screenshots go
  // beside it, named for the test.
  return (std::filesystem::current_path() / "dashboard_browser_test.out").string();
}

class DashboardBrowserTest : public LotHarness {};

TEST_F(DashboardBrowserTest, AnOperatorSeesTheLotAndActsOnItInChromium) {
  const std::string browser_dir = std::string(VALET_SOURCE_DIR) + "/tests/browser";
  const std::string chromium = "/usr/bin/chromium";
  ASSERT_TRUE(std::filesystem::exists(chromium))
      << chromium << " is missing: run scripts/install-deps (it installs Debian's chromium)";
  ASSERT_TRUE(std::filesystem::exists(NODE_BIN)) << NODE_BIN << " is missing: run scripts/install-deps";
  ASSERT_TRUE(std::filesystem::exists(browser_dir + "/node_modules/puppeteer-core"))
      << "tests/browser/node_modules is missing: run scripts/install-deps (npm ci there)";

  Options options;
  options.operator_token = kToken;
  StartLot({OnVertex(2), OnVertex(5), OnVertex(12)}, options);
  StartCar(0, {"car-1"});
  StartCar(1, {"car-2"});
  StartCar(2, {"car-3"});

  const std::string token_file = dir_.Write("dashboard.token", kToken + "\n").string();
  std::filesystem::permissions(token_file, std::filesystem::perms::owner_read |
                                               std::filesystem::perms::owner_write);
  std::string why;
  auto dashboard = ChildProcess::Start(
      {.binary = VALETCTL_BIN,
       .args = {"--server", server_address(), "--token-file", token_file, "dashboard", "--listen",
                "127.0.0.1:0"},
       .log = dir_.File("dashboard.log"),
       .listening_prefix = "valetctl dashboard listening on "},
      &why);
  ASSERT_TRUE(dashboard) << why;

  std::filesystem::remove_all(OutDir());
  const ProcessResult run = RunProcess(
      {NODE_BIN, browser_dir + "/dashboard_test.mjs"}, std::chrono::minutes(4),
      {"DASHBOARD_URL=http://" + dashboard->address() + "/", "VALET_TOKEN=" + kToken,
       "OUT_DIR=" + OutDir(), "CHROMIUM=" + chromium, "SEND_CAR=car-1", "SEND_TO=14", "BLOCK=9",
       "MOVE_CAR=car-2", "MOVE_TO=16", "READONLY_VERTEX=3"});
  std::cout << run.out;
  ASSERT_EQ(run.exit_code, 0) << run.out << run.err << "\n---- dashboard\n"
                              << dashboard->Log() << Logs();
  EXPECT_NE(run.out.find("RESULT pass"), std::string::npos);
  for (const char* png : {"01-lot.png", "02-moving.png", "03-blocked.png", "04-paused.png",
                          "05-audit.png", "06-read-only.png"}) {
    EXPECT_GT(std::filesystem::file_size(OutDir() + "/" + png), 10000u) << png;
  }

  // valet-server agrees with what the page showed.
  auto cars = Cars();
  ASSERT_EQ(cars.size(), 3u);
  EXPECT_EQ(cars["car-1"].vertex_id(), 14) << "the car sent from the page stands on its target";
  for (const auto& [id, car] : cars) EXPECT_EQ(car.state(), v1::CAR_PAUSED) << id;
  EXPECT_TRUE(cars["car-2"].has_grant()) << "car-2 was paused on its way";
  {
    grpc::ClientContext c;
    c.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
    c.AddMetadata("authorization", "Bearer " + kToken);
    auto channel = grpc::CreateChannel(server_address(), grpc::InsecureChannelCredentials());
    auto admin = v1::Admin::NewStub(channel);
    v1::ListVerticesReply vertices;
    ASSERT_TRUE(admin->ListVertices(&c, {}, &vertices).ok());
    EXPECT_EQ(vertices.vertices(8).state(), v1::VERTEX_BLOCKED) << "vertex 9, blocked from the page";
    EXPECT_EQ(vertices.vertices(2).state(), v1::VERTEX_FREE) << "vertex 3: the read-only block was refused";
  }
  // Pause stopped the robots themselves, as the simulator sees them.
  for (int robot = 0; robot < 3; ++robot) EXPECT_TRUE(RobotAtRest(robot)) << "robot " << robot;
  EXPECT_EQ(dashboard->Stop(SIGTERM, kLong), 0) << dashboard->Log();
}

}  // namespace
}  // namespace valet::testing
