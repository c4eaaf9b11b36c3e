// valet-server's /metrics scraped by a real Prometheus (Debian's package,
// started here on a private port with a generated config): after a scripted
// run with known grants, refusals and an obstruction, Prometheus's query API
// returns exactly those counts and a grant-latency histogram with both
// grants in it. If Prometheus could not parse the exposition, `up` would be
// 0 and no valet_ series would exist.
#include <httplib.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "tests/server/metrics/exposition_grammar.h"
#include "tests/server/rpc/rpc_fixture.h"
#include "tests/support/process.h"

namespace valet::testing {
namespace {

// A port nobody listens on now (bound to 0, read, closed). Prometheus has
// no way to report a port it picked itself.
int FreePort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
  socklen_t len = sizeof addr;
  getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  close(fd);
  return ntohs(addr.sin_port);
}

class PrometheusTest : public RpcTest {
 protected:
  int MetricsPort() {
    std::smatch m;
    const std::string log = server_->Log();
    const std::regex line("event=metrics_serving listen=\\S+ port=([0-9]+)");
    return std::regex_search(log, m, line) ? std::stoi(m[1]) : 0;
  }

  void StartPrometheus(int target_port) {
    const std::string config = dir_.File("prometheus.yml");
    std::ofstream(config) << "global:\n  scrape_interval: 1s\n  scrape_timeout: 1s\n"
                             "scrape_configs:\n  - job_name: valet\n    static_configs:\n"
                             "      - targets: ['127.0.0.1:"
                          << target_port << "']\n";
    prometheus_port_ = FreePort();
    std::string why;
    prometheus_ = ChildProcess::Start(
        {.binary = VALET_PROMETHEUS_BIN,
         .args = {"--config.file=" + config, "--storage.tsdb.path=" + dir_.File("tsdb"),
                  "--web.listen-address=127.0.0.1:" + std::to_string(prometheus_port_)},
         .log = dir_.File("prometheus.log")},
        &why);
    ASSERT_NE(prometheus_, nullptr) << why;
    ASSERT_TRUE(prometheus_->WaitForLog("Server is ready to receive web requests", 60s))
        << prometheus_->Log();
  }

  // The value of the single series `query` selects, from Prometheus's HTTP
  // query API; nullopt while it has none.
  std::optional<double> Query(const std::string& query) {
    httplib::Client client("127.0.0.1", prometheus_port_);
    auto res = client.Get("/api/v1/query", {{"query", query}}, httplib::Headers{});
    if (!res || res->status != 200) return std::nullopt;
    const auto body = nlohmann::json::parse(res->body, nullptr, false);
    if (body.is_discarded() || body["status"] != "success") return std::nullopt;
    const auto& result = body["data"]["result"];
    if (!result.is_array() || result.size() != 1) return std::nullopt;
    return std::stod(result[0]["value"][1].get<std::string>());
  }

  // Waits (scrapes come every second) until `query` reads `expected`.
  void ExpectEventually(const std::string& query, double expected) {
    const auto until = std::chrono::steady_clock::now() + 60s;
    std::optional<double> last;
    while (std::chrono::steady_clock::now() < until) {
      last = Query(query);
      if (last && *last == expected) return;
      std::this_thread::sleep_for(200ms);
    }
    ADD_FAILURE() << query << " is " << (last ? std::to_string(*last) : "absent")
                  << ", expected " << expected << "\n" << prometheus_->Log();
  }

  std::unique_ptr<ChildProcess> prometheus_;
  int prometheus_port_ = 0;
};

TEST_F(PrometheusTest, ScrapesTheKnownCountsOfAScriptedRun) {
  // Whole-path rules (rules.h R2), so that car-b's way through car-a's 6 is
  // denied; pipelined, it would be granted behind car-a.
  StartServer(LotWithPipelining("seed-16", false), {"--metrics-listen", "127.0.0.1:0"});
  const int metrics_port = MetricsPort();
  ASSERT_GT(metrics_port, 0) << server_->Log();
  {
    // The endpoint's own text passes the grammar before Prometheus reads it.
    httplib::Client client("127.0.0.1", metrics_port);
    auto res = client.Get("/metrics");
    ASSERT_TRUE(res);
    EXPECT_EQ(res->get_header_value("Content-Type"), "text/plain; version=0.0.4; charset=utf-8");
    auto parsed = ParseExposition(res->body);
    EXPECT_TRUE(parsed.ok()) << parsed.status().ToString();
    EXPECT_EQ(client.Get("/")->status, 404);
  }
  StartPrometheus(metrics_port);

  auto a = Car("car-a", 1);
  auto b = Car("car-b", 2);
  auto c = Car("car-c", 3);
  // Scrapes run over seconds: without heartbeats the cars would be lost.
  for (CarClient* car : {a.get(), b.get(), c.get()}) car->StartHeartbeats();
  v1::ReservePathReply reply;
  ASSERT_TRUE(a->ReservePath({1, 6, 10, 14}, false, &reply).ok());  // grant 1
  ASSERT_TRUE(c->ReservePath({3, 7, 8}, false, &reply).ok());       // grant 2
  EXPECT_EQ(b->ReservePath({2, 6, 5}, false, &reply).error_code(),  // 6 is car-a's: denied
            grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_EQ(b->ReservePath({2, 3}, false, &reply).error_code(),  // no edge 2-3
            grpc::StatusCode::INVALID_ARGUMENT);
  v1::CarReport obstruction;
  obstruction.mutable_exception()->set_level(v1::URGENT);
  obstruction.mutable_exception()->set_kind(v1::OBSTRUCTION);
  obstruction.mutable_exception()->set_vertex_id(6);
  ASSERT_TRUE(a->Report(obstruction));
  // Cleared at once, before the lot's obstruction timeout could shut it down.
  obstruction.mutable_exception()->set_cleared(true);
  ASSERT_TRUE(a->Report(obstruction));

  ExpectEventually("up{job=\"valet\"}", 1);
  ExpectEventually("valet_grants_total", 2);
  ExpectEventually("valet_reservation_requests_total", 3);
  ExpectEventually("valet_reservation_outcomes_total{outcome=\"granted\"}", 2);
  ExpectEventually("valet_reservation_outcomes_total{outcome=\"denied\"}", 1);
  ExpectEventually("valet_reserve_refused_total{code=\"FAILED_PRECONDITION\"}", 1);
  ExpectEventually("valet_reserve_refused_total{code=\"INVALID_ARGUMENT\"}", 1);
  ExpectEventually("valet_obstructions_total{level=\"URGENT\"}", 1);
  ExpectEventually("valet_exceptions_total", 1);
  ExpectEventually("valet_cars{state=\"connected\"}", 3);
  ExpectEventually("valet_holds{kind=\"reserved\"}", 5);  // 6, 10, 14 and 7, 8
  // The grant-latency histogram holds both grants, and a quantile exists.
  ExpectEventually("valet_grant_latency_seconds_count", 2);
  ExpectEventually("valet_grant_latency_seconds_bucket{le=\"+Inf\"}", 2);
  const auto p99 = Query("histogram_quantile(0.99, valet_grant_latency_seconds_bucket)");
  ASSERT_TRUE(p99.has_value());
  EXPECT_GT(*p99, 0);
  EXPECT_LE(*p99, 10);
  const auto commits = Query("valet_ledger_commits_total");
  ASSERT_TRUE(commits.has_value());
  EXPECT_GE(*commits, 5);  // three attaches, two grants, a deny, the exception rows
  prometheus_->Stop(SIGTERM, 20s);
}

// The alert rules docs/operating.md shows load into Prometheus (promtool,
// from the same package), so the manual's examples cannot rot.
TEST(PrometheusRulesTest, TheDocumentedAlertRulesLoad) {
  std::ifstream in(std::string(VALET_SOURCE_DIR) + "/docs/operating.md");
  std::stringstream page;
  page << in.rdbuf();
  const std::string text = page.str();
  const std::size_t begin = text.find("\n    groups:\n");
  ASSERT_NE(begin, std::string::npos) << "no alert rules block in docs/operating.md";
  const std::size_t end = text.find("\n\n", begin + 1);
  std::stringstream block(text.substr(begin + 1, end - begin - 1));
  TempDir dir;
  const std::string rules = dir.File("rules.yml");
  std::ofstream out(rules);
  int count = 0;
  for (std::string line; std::getline(block, line);) {
    out << line.substr(std::min<std::size_t>(4, line.size())) << "\n";
    count += line.find("- alert:") != std::string::npos ? 1 : 0;
  }
  out.close();
  EXPECT_GE(count, 4);
  const ProcessResult r = RunProcess({VALET_PROMTOOL_BIN, "check", "rules", rules});
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("SUCCESS: " + std::to_string(count) + " rules found"), std::string::npos)
      << r.out << r.err;
}

}  // namespace
}  // namespace valet::testing
