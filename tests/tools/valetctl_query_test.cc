// valetctl's read-only commands against a real valet-server, in each
// format, and the exit codes a script relies on (1 refused, 2 usage,
// 3 unreachable) with their messages.
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include "tests/tools/ctl_fixture.h"

namespace valet::testing {
namespace {

// Where each column of a table starts, read from its header line.
std::vector<std::size_t> ColumnStarts(const std::string& header) {
  std::vector<std::size_t> starts = {0};
  for (std::size_t i = 2; i < header.size(); ++i) {
    if (header[i] != ' ' && header[i - 1] == ' ' && header[i - 2] == ' ') starts.push_back(i);
  }
  return starts;
}

// Every row has a value starting exactly under each header name.
void ExpectAligned(const std::vector<std::string>& lines) {
  ASSERT_FALSE(lines.empty());
  const auto starts = ColumnStarts(lines[0]);
  for (std::size_t r = 1; r < lines.size(); ++r) {
    for (std::size_t c = 1; c < starts.size(); ++c) {
      ASSERT_LT(starts[c], lines[r].size()) << "row " << r << ": " << lines[r];
      EXPECT_NE(lines[r][starts[c]], ' ') << "row " << r << " col " << c << ": " << lines[r];
      EXPECT_EQ(lines[r][starts[c] - 1], ' ') << "row " << r << " col " << c << ": " << lines[r];
    }
  }
}

using QueryTest = CtlTest;

TEST_F(QueryTest, Lot_DescribesTheLotInEachFormat) {
  auto table = Ctl({"lot"});
  ASSERT_CTL_OK(table);
  const auto lines = Lines(table.out);
  ASSERT_GE(lines.size(), 15u);
  EXPECT_EQ(lines[0], "name                      seed-16");
  EXPECT_EQ(lines[5], "charging                  13,16");
  EXPECT_NE(table.out.find("\nheartbeat_timeout_s       3600.0\n"), std::string::npos) << table.out;

  auto json = Ctl({"lot", "--format", "json"});
  ASSERT_CTL_OK(json);
  const auto objects = JsonLines(json.out);
  ASSERT_EQ(objects.size(), 1u);
  EXPECT_EQ(objects[0]["name"], "seed-16");
  EXPECT_EQ(objects[0]["vertices"], 16);
  EXPECT_EQ(objects[0]["edges"], 16);
  EXPECT_EQ(objects[0]["charging"], nlohmann::json::array({13, 16}));
  EXPECT_EQ(objects[0]["parking"], nlohmann::json::array({2, 3, 5, 8, 9, 12, 14, 15}));
  EXPECT_EQ(objects[0]["one_way_lanes"], false);

  auto csv = Ctl({"lot", "--format", "csv"});
  ASSERT_CTL_OK(csv);
  const auto rows = Lines(csv.out);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].rfind("name,vertices,edges,dropoff,pickup,charging,parking,battery_low,", 0), 0u)
      << rows[0];
  EXPECT_EQ(rows[1].rfind("seed-16,16,16,1,4,\"13,16\",\"2,3,5,8,9,12,14,15\",0.3,", 0), 0u)
      << rows[1];
}

TEST_F(QueryTest, Vertices_ShowStateHolderAndGrantInEachFormat) {
  std::int64_t grant = 0;
  auto car = CarWithGrant("car-1", {5, 6, 10, 13}, &grant);
  ASSERT_GT(grant, 0);
  ASSERT_CTL_OK(Ctl({"block", "9", "--reason", "puddle"}));

  auto csv = Ctl({"vertices", "--format", "csv"});
  ASSERT_CTL_OK(csv);
  const auto rows = Lines(csv.out);
  ASSERT_EQ(rows.size(), 17u);
  EXPECT_EQ(rows[0], "vertex,role,x,y,state,holder,grant,neighbours");
  EXPECT_EQ(rows[1], "1,dropoff,20.0,20.0,free,,,6");
  EXPECT_EQ(rows[5], "5,parking,20.0,40.0,occupied,car-1,,6");
  EXPECT_EQ(rows[6], "6,none,40.0,40.0,reserved,car-1," + std::to_string(grant) + ",\"7,5,10,2,1\"");
  EXPECT_EQ(rows[9], "9,parking,20.0,60.0,blocked,#operator,,10");

  auto json = Ctl({"vertices", "--format", "json", "--role", "charging"});
  ASSERT_CTL_OK(json);
  const auto objects = JsonLines(json.out);
  ASSERT_EQ(objects.size(), 2u);
  EXPECT_EQ(objects[0]["vertex"], 13);
  EXPECT_EQ(objects[0]["state"], "reserved");
  EXPECT_EQ(objects[0]["holder"], "car-1");
  EXPECT_EQ(objects[0]["grant"], grant);
  EXPECT_EQ(objects[1]["vertex"], 16);
  EXPECT_EQ(objects[1]["state"], "free");
  EXPECT_TRUE(objects[1]["holder"].is_null());

  auto table = Ctl({"vertices"});
  ASSERT_CTL_OK(table);
  const auto lines = Lines(table.out);
  ASSERT_EQ(lines.size(), 17u);
  EXPECT_EQ(lines[0].rfind("VERTEX  ROLE      X     Y     STATE     HOLDER     GRANT  NEIGHBOURS", 0), 0u)
      << lines[0];
  ExpectAligned(lines);
  EXPECT_NE(lines[9].find("blocked   #operator"), std::string::npos) << lines[9];
}

TEST_F(QueryTest, CarsAndGrants_ShowTheGrantStillAheadInEachFormat) {
  std::int64_t grant = 0;
  auto car = CarWithGrant("car-1", {5, 6, 10, 13}, &grant);
  ASSERT_TRUE(car->Arrive(6).ok());
  ASSERT_TRUE(car->Release(5).ok());
  auto idle = Car("car-2", 4, 0.25);

  auto json = Ctl({"cars", "--format", "json"});
  ASSERT_CTL_OK(json);
  const auto cars = JsonLines(json.out);
  ASSERT_EQ(cars.size(), 2u);
  EXPECT_EQ(cars[0]["car"], "car-1");
  EXPECT_EQ(cars[0]["state"], "driving");
  EXPECT_EQ(cars[0]["battery"], 0.8);
  EXPECT_EQ(cars[0]["grant"], grant);
  EXPECT_EQ(cars[0]["ahead"], nlohmann::json::array({10, 13}));
  EXPECT_EQ(cars[0]["holds"], nlohmann::json::array({6, 10, 13}));
  EXPECT_FALSE(cars[0]["session"].get<std::string>().empty());
  EXPECT_EQ(cars[1]["car"], "car-2");
  EXPECT_EQ(cars[1]["state"], "idle");
  EXPECT_EQ(cars[1]["vertex"], 4);
  EXPECT_TRUE(cars[1]["grant"].is_null());

  auto table = Ctl({"cars"});
  ASSERT_CTL_OK(table);
  const auto lines = Lines(table.out);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0].rfind("CAR    STATE    VERTEX  BATTERY  ROBOT  EPOCH  GRANT  AHEAD  HOLDS", 0), 0u)
      << lines[0];
  EXPECT_EQ(lines[0].find("SESSION"), std::string::npos) << "sessions are for scripts, not tables";
  ExpectAligned(lines);
  EXPECT_NE(lines[1].find("80%"), std::string::npos) << lines[1];
  EXPECT_NE(lines[2].find("25%"), std::string::npos) << lines[2];

  auto grants = Ctl({"grants", "--format", "csv"});
  ASSERT_CTL_OK(grants);
  const auto rows = Lines(grants.out);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0], "grant,car,epoch,path,ahead");
  EXPECT_EQ(rows[1], std::to_string(grant) + ",car-1,1,\"5,6,10,13\",\"10,13\"");

  auto grants_table = Ctl({"grants"});
  ASSERT_CTL_OK(grants_table);
  EXPECT_EQ(Lines(grants_table.out).at(1),
            std::to_string(grant) + "      car-1  1      5,6,10,13  10,13");
}

TEST_F(QueryTest, Stats_CountCarsHoldsAndGrantsInEachFormat) {
  auto car = CarWithGrant("car-1", {5, 6, 10, 13});
  auto json = Ctl({"stats", "--format", "json"});
  ASSERT_CTL_OK(json);
  const auto s = JsonLines(json.out).at(0);
  EXPECT_EQ(s["cars"], 1);
  EXPECT_EQ(s["connected_cars"], 1);
  EXPECT_EQ(s["holds"], 4);
  EXPECT_EQ(s["active_grants"], 1);
  EXPECT_EQ(s["waiting_requests"], 0);
  EXPECT_GE(s["last_audit_seq"].get<int>(), 3);

  auto csv = Ctl({"stats", "--format", "csv"});
  ASSERT_CTL_OK(csv);
  EXPECT_EQ(Lines(csv.out).at(0),
            "commits,tasks,failed_commits,cars,connected_cars,holds,active_grants,"
            "waiting_requests,last_audit_seq,deadlocks,uptime_ms");
  auto table = Ctl({"stats"});
  ASSERT_CTL_OK(table);
  EXPECT_NE(table.out.find("active_grants     1\n"), std::string::npos) << table.out;
}

TEST_F(QueryTest, ExitCode1_TheServerSaidNo) {
  auto r = Ctl({"send", "ghost", "13"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.out, "");
  EXPECT_NE(r.err.find("SendCar refused by valet-server (NOT_FOUND): unknown car 'ghost'"),
            std::string::npos)
      << r.err;
}

TEST_F(QueryTest, ExitCode2_TheCommandLineIsWrong) {
  struct Case {
    std::vector<std::string> args;
    std::string says;
  };
  const std::vector<Case> cases = {
      {{"nosuch"}, "not expected: nosuch"},
      {{"send", "car-1"}, "VERTEX is required"},
      {{"cars", "--format", "xml"}, "xml not in {table,json,csv}"},
      {{"block", "9"}, "--reason is required"},
      {{"audit", "--since", "yesterday"}, "RFC 3339"},
      {{"audit", "--since", "1h", "--until", "2h"}, "is not before --until"},
      {{}, "no command given"},
  };
  for (const Case& c : cases) {
    auto r = Ctl(c.args);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << r.err;
  }
}

TEST(Unreachable, ExitCode3_NamesTheAddressTheCauseAndTheFix) {
  // A port that was just free: nothing listens there.
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  socklen_t len = sizeof addr;
  ASSERT_EQ(getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len), 0);
  const std::string address = "127.0.0.1:" + std::to_string(ntohs(addr.sin_port));
  close(fd);

  for (const char* cmd : {"cars", "audit", "watch", "render"}) {
    std::vector<std::string> argv = {VALETCTL_BIN, "--server", address, cmd};
    if (std::string(cmd) == "render") {
      argv.push_back("--svg");
      argv.push_back("/dev/null");
    }
    auto r = RunProcess(argv);
    EXPECT_EQ(r.exit_code, 3) << cmd << ": " << r.err;
    EXPECT_NE(r.err.find("cannot reach valet-server at " + address + " (connection refused); is it "
                         "running? start it with `valet-server --listen " + address + "`"),
              std::string::npos)
        << cmd << ": " << r.err;
  }
}

}  // namespace
}  // namespace valet::testing
