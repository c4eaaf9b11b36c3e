// The dashboard's HTTP API against a real valet-server (temp database, port
// 0): the JSON shapes the page reads, the guards (Host, CSRF token, Origin,
// content type), bad input answered 4xx with a message that says what to
// fix and nothing written (the audit log's last seq and every vertex's state
// unchanged), the server's own refusals passed through, and the live feed.
#include <httplib.h>
#include <sys/stat.h>

#include <atomic>
#include <thread>

#include "tests/tools/ctl_fixture.h"
#include "tests/tools/xml_check.h"
#include "tools/valetctl/dashboard/dashboard_api.h"
#include "tools/valetctl/dashboard/http_routes.h"
#include "tools/valetctl/dashboard/live_feed.h"

namespace valet::testing {
namespace {

using nlohmann::json;
using ctl::dashboard::DashboardApi;
using ctl::dashboard::DashboardHttp;
using ctl::dashboard::LiveFeed;

const std::string kToken = "dashboard-test-token-7f3a9b21";

class DashboardHttpTest : public CtlTest {
 protected:
  void SetUp() override {
    CtlTest::SetUp();
    StartDashboard({});
  }
  void TearDown() override {
    StopDashboard();
    CtlTest::TearDown();
  }

  void StartDashboard(std::optional<std::string> token) {
    ctl::Connection connection;
    connection.token = std::move(token);
    client_ = std::make_unique<ctl::AdminClient>(address_, std::chrono::milliseconds(5000),
                                                 connection);
    api_ = std::make_unique<DashboardApi>(*client_);
    feed_ = std::make_unique<LiveFeed>(*client_, std::chrono::milliseconds(100));
    auto http = DashboardHttp::Start("127.0.0.1:0", *api_, *feed_);
    ASSERT_TRUE(http.ok()) << http.status().ToString();
    http_ = std::move(*http);
    web_ = std::make_unique<httplib::Client>("127.0.0.1", http_->port());
    web_->set_read_timeout(30, 0);
  }
  void StopDashboard() {
    web_.reset();
    if (feed_) feed_->CloseAll();
    http_.reset();
    feed_.reset();
    api_.reset();
    client_.reset();
  }

  std::string Host() const { return "127.0.0.1:" + std::to_string(http_->port()); }

  // GET `path`: status and parsed body (every answer is JSON).
  std::pair<int, json> Get(const std::string& path, httplib::Headers headers = {}) {
    auto res = web_->Get(path.c_str(), headers);
    EXPECT_TRUE(res) << "GET " << path << ": no answer";
    if (!res) return {0, json()};
    EXPECT_NE(res->get_header_value("Content-Type").find("application/json"), std::string::npos)
        << path;
    return {res->status, json::parse(res->body)};
  }
  // A POST as the page sends it, unless `headers` say otherwise.
  std::pair<int, json> Post(const std::string& path, const std::string& body,
                            httplib::Headers headers = {}, bool csrf = true,
                            const char* type = "application/json") {
    if (csrf) headers.emplace("X-Valet-Csrf", http_->csrf_token());
    auto res = web_->Post(path.c_str(), headers, body, type);
    EXPECT_TRUE(res) << "POST " << path << ": no answer";
    if (!res) return {0, json()};
    return {res->status, json::parse(res->body)};
  }

  // What must not change when a request is refused.
  struct Written {
    std::int64_t last_seq = 0;
    std::vector<std::string> vertex_states;
    bool operator==(const Written&) const = default;
  };
  Written Now() {
    Written w;
    auto [s, stats] = Get("/api/stats");
    EXPECT_EQ(s, 200) << stats.dump();
    w.last_seq = stats.value("last_audit_seq", std::int64_t{-1});
    auto [v, vertices] = Get("/api/vertices");
    for (const auto& x : vertices["vertices"]) w.vertex_states.push_back(x["state"]);
    return w;
  }

  std::unique_ptr<ctl::AdminClient> client_;
  std::unique_ptr<DashboardApi> api_;
  std::unique_ptr<LiveFeed> feed_;
  std::unique_ptr<DashboardHttp> http_;
  std::unique_ptr<httplib::Client> web_;
};

TEST_F(DashboardHttpTest, ReadRoutesAnswerTheShapesThePageReads) {
  auto car = Car("car-a", 1);
  {
    auto [s, lot] = Get("/api/lot");
    ASSERT_EQ(s, 200) << lot.dump();
    EXPECT_EQ(lot["name"], "seed-16");
    EXPECT_EQ(lot["vertices"], 16);
  }
  {
    auto [s, v] = Get("/api/vertices");
    ASSERT_EQ(s, 200);
    ASSERT_EQ(v["vertices"].size(), 16u);
    EXPECT_EQ(v["vertices"][0]["vertex"], 1);
    EXPECT_EQ(v["vertices"][0]["state"], "occupied");
    EXPECT_EQ(v["vertices"][0]["holder"], "car-a");
    EXPECT_EQ(v["vertices"][0]["role"], "dropoff");
  }
  {
    auto [s, c] = Get("/api/cars");
    ASSERT_EQ(s, 200);
    ASSERT_EQ(c["cars"].size(), 1u);
    EXPECT_EQ(c["cars"][0]["car"], "car-a");
    EXPECT_EQ(c["cars"][0]["vertex"], 1);
    EXPECT_TRUE(c["cars"][0]["pose"].is_null()) << "no pose reported";
  }
  {
    auto [s, st] = Get("/api/stats");
    ASSERT_EQ(s, 200);
    EXPECT_EQ(st["connected_cars"], 1);
    EXPECT_GT(st["last_audit_seq"], 0);
  }
  {
    auto [s, a] = Get("/api/audit?car=car-a&limit=1");
    ASSERT_EQ(s, 200) << a.dump();
    ASSERT_EQ(a["rows"].size(), 1u);
    EXPECT_EQ(a["rows"][0]["car"], "car-a");
    EXPECT_EQ(a["rows"][0]["kind"], "enter");
    // A full page says where the next one starts.
    EXPECT_EQ(a["next_after_seq"], a["rows"][0]["seq"]);
    auto [s2, rest] = Get("/api/audit?car=car-a&after_seq=" + a["next_after_seq"].dump());
    ASSERT_EQ(s2, 200);
    for (const auto& row : rest["rows"]) EXPECT_GT(row["seq"], a["rows"][0]["seq"]);
    EXPECT_TRUE(rest["next_after_seq"].is_null());
  }
  {
    auto [s, v] = Get("/api/verify");
    ASSERT_EQ(s, 200);
    EXPECT_EQ(v["ok"], true);
    EXPECT_TRUE(v["first_bad_row"].is_null());
    EXPECT_GT(v["rows"], 0);
  }
  {
    auto [s, m] = Get("/api/map");
    ASSERT_EQ(s, 200);
    const auto xml = CheckXml(m["svg"].get<std::string>());
    ASSERT_TRUE(xml.ok) << xml.error;
    EXPECT_EQ(xml.counts.at("circle"), 16);
    EXPECT_NE(m["svg"].get<std::string>().find("data-car=\"car-a\""), std::string::npos);
    auto [s2, past] = Get("/api/map?at_ms=1");  // before the log began: an empty lot
    ASSERT_EQ(s2, 200) << past.dump();
    EXPECT_EQ(past["svg"].get<std::string>().find("data-car="), std::string::npos);
  }
  {
    auto [s, session] = Get("/api/session");
    ASSERT_EQ(s, 200);
    EXPECT_EQ(session["csrf"], http_->csrf_token());
    EXPECT_EQ(session["server_needs_token"], false);
  }
  {
    auto res = web_->Get("/");
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 200);
    EXPECT_NE(res->body.find("<script src=\"/app.js\""), std::string::npos);
    auto js = web_->Get("/app.js");
    ASSERT_TRUE(js);
    EXPECT_NE(js->get_header_value("Content-Type").find("javascript"), std::string::npos);
  }
}

TEST_F(DashboardHttpTest, BadInputIsRefusedWith4xxAndAMessageAndWritesNothing) {
  auto car = Car("car-a", 1);
  const Written before = Now();
  const httplib::Headers none;
  struct Case {
    std::string what;
    std::function<std::pair<int, json>()> send;
    int status;
    std::string message;  // a part of the error
  };
  const std::vector<Case> cases = {
      {"no CSRF header", [&] { return Post("/api/actions/block", R"({"vertex":7,"reason":"x"})", none, false); },
       403, "X-Valet-Csrf"},
      {"wrong CSRF header",
       [&] { return Post("/api/actions/block", R"({"vertex":7,"reason":"x"})", {{"X-Valet-Csrf", "0123"}}, false); },
       403, "X-Valet-Csrf"},
      {"another site's Origin",
       [&] { return Post("/api/actions/block", R"({"vertex":7,"reason":"x"})", {{"Origin", "http://evil.example"}}); },
       403, "Origin 'http://evil.example'"},
      {"a form's content type",
       [&] { return Post("/api/actions/block", "vertex=7", none, true, "application/x-www-form-urlencoded"); },
       415, "application/json"},
      {"a Host that is not the dashboard (DNS rebinding)",
       [&] { return Get("/api/cars", {{"Host", "evil.example:80"}}); }, 403, "Host 'evil.example:80'"},
      {"body not JSON", [&] { return Post("/api/actions/block", "{vertex:"); }, 400, "not JSON"},
      {"body an array", [&] { return Post("/api/actions/block", "[7]"); }, 400, "JSON object, not array"},
      {"unknown field", [&] { return Post("/api/actions/block", R"({"vertx":7,"reason":"x"})"); }, 400,
       "unknown field 'vertx'"},
      {"no vertex", [&] { return Post("/api/actions/block", R"({"reason":"x"})"); }, 400, "vertex must be"},
      {"vertex as text", [&] { return Post("/api/actions/block", R"({"vertex":"7","reason":"x"})"); }, 400,
       "vertex must be"},
      {"vertex 0", [&] { return Post("/api/actions/block", R"({"vertex":0,"reason":"x"})"); }, 400,
       "1 or more"},
      {"no reason", [&] { return Post("/api/actions/block", R"({"vertex":7})"); }, 400, "reason: say why"},
      {"car as a number", [&] { return Post("/api/actions/pause", R"({"car":7,"reason":"x"})"); }, 400,
       "car must be a string"},
      {"send without a car", [&] { return Post("/api/actions/send", R"({"vertex":7,"reason":"x"})"); }, 400,
       "car: name the car"},
      {"unknown action", [&] { return Post("/api/actions/teleport", "{}"); }, 404, "no action 'teleport'"},
      {"a malformed operator token",
       [&] { return Post("/api/actions/block", R"({"vertex":7,"reason":"x"})", {{"X-Valet-Operator-Token", "a b"}}); },
       400, "X-Valet-Operator-Token"},
      // The server's own refusals, passed through with its message.
      {"a vertex the lot lacks", [&] { return Post("/api/actions/block", R"({"vertex":99,"reason":"x"})"); }, 400,
       "BlockVertex refused by valet-server (INVALID_ARGUMENT)"},
      {"an unknown car", [&] { return Post("/api/actions/send", R"({"car":"car-zz","vertex":14,"reason":"x"})"); },
       404, "SendCar refused by valet-server (NOT_FOUND)"},
      {"an invalid car id", [&] { return Post("/api/actions/pause", R"({"car":"bad id!","reason":"x"})"); }, 400,
       "Pause refused by valet-server (INVALID_ARGUMENT)"},
      {"resync without a car", [&] { return Post("/api/actions/resync", R"({"vertex":1,"reason":"x"})"); }, 400,
       "car: name the car"},
      {"resync of an unknown car",
       [&] { return Post("/api/actions/resync", R"({"car":"car-zz","vertex":1,"reason":"x"})"); }, 404,
       "ResyncCar refused by valet-server (NOT_FOUND)"},
      {"resync of a car that reported no pose",
       [&] { return Post("/api/actions/resync", R"({"car":"car-a","vertex":1,"reason":"x"})"); }, 409,
       "ResyncCar refused by valet-server (FAILED_PRECONDITION)"},
      {"blocking an occupied vertex", [&] { return Post("/api/actions/block", R"({"vertex":1,"reason":"x"})"); },
       409, "FAILED_PRECONDITION"},
      {"audit vertex as text", [&] { return Get("/api/audit?vertex=abc"); }, 400, "vertex must be a vertex id"},
      {"audit limit 0", [&] { return Get("/api/audit?limit=0"); }, 400, "limit must be 1..1000"},
      {"audit limit too big", [&] { return Get("/api/audit?limit=5000"); }, 400, "limit must be 1..1000"},
      {"audit since not a time", [&] { return Get("/api/audit?since=yesterday"); }, 400, "since: "},
      {"audit unknown filter", [&] { return Get("/api/audit?cars=car-a"); }, 400, "unknown audit filter 'cars'"},
      {"audit bad car id", [&] { return Get("/api/audit?car=bad%20id!"); }, 400,
       "QueryAudit refused by valet-server (INVALID_ARGUMENT)"},
      {"map at a negative time", [&] { return Get("/api/map?at_ms=-1"); }, 400, "at_ms must be"},
      {"an unknown API", [&] { return Get("/api/nope"); }, 404, "no such page or API: GET /api/nope"},
  };
  for (const Case& c : cases) {
    auto [status, body] = c.send();
    EXPECT_EQ(status, c.status) << c.what << ": " << body.dump();
    ASSERT_TRUE(body.contains("error")) << c.what << ": " << body.dump();
    EXPECT_NE(body["error"].get<std::string>().find(c.message), std::string::npos)
        << c.what << ": " << body["error"];
  }
  EXPECT_EQ(Now(), before) << "a refused request changed the lot or the audit log";
}

TEST_F(DashboardHttpTest, ActionsReachTheServerAndAreAudited) {
  auto [s, r] = Post("/api/actions/block", R"({"vertex":7,"reason":"cones on 7"})");
  ASSERT_EQ(s, 200) << r.dump();
  EXPECT_EQ(r["blocked"], true);
  auto [sv, v] = Get("/api/vertices");
  EXPECT_EQ(v["vertices"][6]["state"], "blocked");
  auto [sa, audit] = Get("/api/audit?kind=block&vertex=7");
  ASSERT_EQ(audit["rows"].size(), 1u);
  EXPECT_NE(audit["rows"][0]["detail"].get<std::string>().find("cones on 7"), std::string::npos);
  auto [su, u] = Post("/api/actions/unblock", R"({"vertex":7,"reason":"cleared"})");
  ASSERT_EQ(su, 200) << u.dump();
  auto [sv2, v2] = Get("/api/vertices");
  EXPECT_EQ(v2["vertices"][6]["state"], "free");
  auto [sp, p] = Post("/api/actions/pause", R"({"reason":"drill"})");
  ASSERT_EQ(sp, 200) << p.dump();
  EXPECT_TRUE(p["paused"].is_array());
}

// The actions ActionsReachTheServerAndAreAudited does not take: each reads
// its own fields (and refuses others) and reaches valet-server.
TEST_F(DashboardHttpTest, TheOtherActionsReadTheirFieldsAndReachTheServer) {
  auto [sr, r] = Post("/api/actions/resume", R"({"reason":"drill over"})");
  ASSERT_EQ(sr, 200) << r.dump();
  EXPECT_TRUE(r["resumed"].is_array());
  EXPECT_EQ(r["reason"], "drill over");

  auto [sf0, f0] = Post("/api/actions/release", R"({"vertex":7})");
  EXPECT_EQ(sf0, 400) << f0.dump();
  EXPECT_NE(f0["error"].get<std::string>().find("reason: say why"), std::string::npos) << f0.dump();
  auto [sf, f] = Post("/api/actions/release", R"({"vertex":7,"reason":"stale hold"})");
  EXPECT_EQ(sf, 409) << f.dump();  // valet-server's answer: vertex 7 is free
  EXPECT_NE(f["error"].get<std::string>().find("ForceRelease"), std::string::npos) << f.dump();

  auto [sd0, d0] = Post("/api/actions/dropoff", "{}");
  EXPECT_EQ(sd0, 400) << d0.dump();
  EXPECT_NE(d0["error"].get<std::string>().find("drop-off"), std::string::npos) << d0.dump();
  auto [sd1, d1] = Post("/api/actions/dropoff", R"({"car":"car-1","reason":"x"})");
  EXPECT_EQ(sd1, 400) << d1.dump();
  EXPECT_NE(d1["error"].get<std::string>().find("unknown field 'reason'"), std::string::npos)
      << d1.dump();
  auto [sd2, d2] = Post("/api/actions/dropoff", R"({"car":"car-zz"})");
  EXPECT_EQ(sd2, 404) << d2.dump();  // valet-server's answer: no such car

  auto [sp, p] = Post("/api/actions/pickup", R"({"vertex":1})");
  EXPECT_EQ(sp, 400) << p.dump();
  EXPECT_NE(p["error"].get<std::string>().find("unknown field 'vertex'"), std::string::npos)
      << p.dump();

  auto [ss0, s0] = Post("/api/actions/shutdown", "{}");
  EXPECT_EQ(ss0, 400) << s0.dump();
  EXPECT_NE(s0["error"].get<std::string>().find("reason: say why"), std::string::npos) << s0.dump();
  auto [ss, sd] = Post("/api/actions/shutdown", R"({"reason":"end of the day"})");
  ASSERT_EQ(ss, 200) << sd.dump();
  EXPECT_EQ(sd["reason"], "end of the day");
  EXPECT_TRUE(sd["stopping"].is_array());
}

TEST_F(DashboardHttpTest, OnATokenServerAnActionWithoutThePagesTokenGetsTheServersRefusal) {
  const std::string tokens = dir_.Write("ops.tokens", kToken + "\n").string();
  chmod(tokens.c_str(), 0600);
  StopDashboard();
  StartServer({"--operator-tokens", tokens});
  StartDashboard(kToken);  // the dashboard reads with the token; the page has none yet
  auto [ss, session] = Get("/api/session");
  EXPECT_EQ(session["server_needs_token"], true) << session.dump();
  EXPECT_NE(session["note"].get<std::string>().find("read-only"), std::string::npos);
  auto [sc, cars] = Get("/api/cars");
  EXPECT_EQ(sc, 200) << "reads carry the dashboard's token: " << cars.dump();
  const Written before = Now();
  auto [s, r] = Post("/api/actions/block", R"({"vertex":7,"reason":"x"})");
  EXPECT_EQ(s, 401) << r.dump();
  EXPECT_NE(r["error"].get<std::string>().find("BlockVertex refused by valet-server (UNAUTHENTICATED)"),
            std::string::npos) << r["error"];
  EXPECT_NE(r["error"].get<std::string>().find("enter the operator token on the page"),
            std::string::npos) << r["error"];
  EXPECT_EQ(Now(), before);
  auto [s2, r2] = Post("/api/actions/block", R"({"vertex":7,"reason":"x"})",
                       {{"X-Valet-Operator-Token", kToken}});
  EXPECT_EQ(s2, 200) << r2.dump();
}

TEST_F(DashboardHttpTest, TheEventStreamSendsStatesAndTheServersEvents) {
  std::mutex mu;
  std::condition_variable cv;
  std::string seen;
  std::atomic<bool> stop{false};
  std::thread reader([&] {
    httplib::Client sse("127.0.0.1", http_->port());
    sse.set_read_timeout(60, 0);
    sse.Get("/api/events", [&](const char* data, std::size_t n) {
      {
        std::lock_guard lock(mu);
        seen.append(data, n);
      }
      cv.notify_all();
      return !stop.load();
    });
  });
  auto wait_for = [&](const std::string& text) {
    std::unique_lock lock(mu);
    return cv.wait_for(lock, kWait, [&] { return seen.find(text) != std::string::npos; });
  };
  EXPECT_TRUE(wait_for("event: state\ndata: {")) << "no state within " << kWait.count() << " s";
  EXPECT_TRUE(wait_for("\"svg\":"));
  auto [s, r] = Post("/api/actions/block", R"({"vertex":9,"reason":"sse test"})");
  ASSERT_EQ(s, 200) << r.dump();
  EXPECT_TRUE(wait_for("\"kind\":\"block\"")) << seen.substr(0, 2000);
  EXPECT_TRUE(wait_for("\"9\":\"blocked\"")) << "a later state shows vertex 9 blocked";
  stop = true;
  feed_->CloseAll();  // ends the stream, so the reader returns
  reader.join();
}

}  // namespace
}  // namespace valet::testing
