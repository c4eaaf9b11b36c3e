// The metrics registry and the server's metrics: the exposition text parses
// under the format's grammar, names and units follow Prometheus's
// conventions, counters only grow, and audit rows count where they should.
#include <gtest/gtest.h>
#include <httplib.h>

#include <regex>
#include <set>
#include <thread>

#include "server/metrics/metrics_http.h"
#include "server/metrics/process_metrics.h"
#include "server/metrics/server_metrics.h"
#include "tests/server/metrics/exposition_grammar.h"

namespace valet::testing {
namespace {

using metrics::Registry;
using metrics::ServerMetrics;

AuditRecord Row(std::string kind, std::string detail = "") {
  AuditRecord r;
  r.kind = ParseAuditKind(kind).value();  // throws (fails the test) on a typo
  r.detail = std::move(detail);
  return r;
}

ParsedExposition Parse(const std::string& text) {
  auto parsed = ParseExposition(text);
  EXPECT_TRUE(parsed.ok()) << parsed.status().ToString() << "\n" << text;
  return parsed.ok() ? *parsed : ParsedExposition{};
}

// The server's registry as valet-server fills it, process metrics included.
std::unique_ptr<ServerMetrics> FullMetrics() {
  auto m = std::make_unique<ServerMetrics>();
  metrics::AddProcessMetrics(m->registry());
  return m;
}

TEST(MetricsExposition, ParsesUnderTheTextFormatGrammar) {
  auto m = FullMetrics();
  m->ledger().commit_seconds->Observe(0.003);
  m->ledger().tasks_per_commit->Observe(5);
  m->ObserveGrant(0.02);
  m->CountReserveRefused(9);
  const ParsedExposition e = Parse(m->registry().Render());
  EXPECT_GE(e.types.size(), 20u);
  for (const auto& [family, type] : e.types) {
    EXPECT_EQ(e.help.count(family), 1u) << family << " has no HELP";
  }
  EXPECT_EQ(e.values.at("valet_ledger_commit_duration_seconds_bucket{le=\"0.0025\"}"), 0);
  EXPECT_EQ(e.values.at("valet_ledger_commit_duration_seconds_bucket{le=\"0.005\"}"), 1);
  EXPECT_EQ(e.values.at("valet_ledger_commit_duration_seconds_count"), 1);
  EXPECT_DOUBLE_EQ(e.values.at("valet_ledger_commit_duration_seconds_sum"), 0.003);
  EXPECT_EQ(e.values.at("valet_reserve_refused_total{code=\"FAILED_PRECONDITION\"}"), 1);
  EXPECT_GT(e.values.at("process_resident_memory_bytes"), 0);
  EXPECT_GE(e.values.at("process_threads"), 1);
  EXPECT_GE(e.values.at("process_open_fds"), 3);
}

// Prometheus's naming conventions: snake_case with the valet_ (or process_)
// prefix; counters end in _total; a quantity with a unit says it in base
// units (_seconds, _bytes); no label can carry a car or a vertex id.
TEST(MetricsExposition, NamesAndUnitsFollowTheConventions) {
  auto m = FullMetrics();
  const ParsedExposition e = Parse(m->registry().Render());
  const std::regex snake("(valet|process)_[a-z0-9_]+");
  const std::set<std::string> kAllowedLabels = {"outcome", "code", "level", "mission", "state",
                                                "kind", "le", "version", "lot"};
  for (const auto& [family, type] : e.types) {
    SCOPED_TRACE(family);
    EXPECT_TRUE(std::regex_match(family, snake));
    const bool total = family.size() > 6 && family.substr(family.size() - 6) == "_total";
    EXPECT_EQ(type == "counter", total) << "counters and only counters end in _total";
    for (const char* wrong : {"_ms", "_milliseconds", "_kb", "_mb", "_percent", "_count_total"}) {
      EXPECT_EQ(family.find(wrong), std::string::npos) << "not a base unit: " << wrong;
    }
    if (family.find("duration") != std::string::npos || family.find("latency") != std::string::npos) {
      EXPECT_NE(family.find("_seconds"), std::string::npos) << "a time is in seconds";
    }
    if (family.find("size") != std::string::npos || family.find("memory") != std::string::npos) {
      EXPECT_NE(family.find("_bytes"), std::string::npos) << "a size is in bytes";
    }
  }
  for (const ParsedSample& s : e.samples) {
    for (const auto& [label, value] : s.labels) {
      EXPECT_EQ(kAllowedLabels.count(label), 1u) << s.name << " has label " << label;
    }
  }
}

TEST(MetricsExposition, CountersOnlyGrowWhileThreadsIncrement) {
  auto m = std::make_unique<ServerMetrics>();
  std::atomic<bool> stop{false};
  std::vector<std::thread> writers;
  for (int t = 0; t < 4; ++t) {
    writers.emplace_back([&] {
      while (!stop) {
        m->CountAuditRow(Row("grant"));
        m->ledger().commits->Add();
        m->ObserveGrant(0.001);
      }
    });
  }
  std::map<std::string, double> before;
  for (int round = 0; round < 50; ++round) {
    const ParsedExposition e = Parse(m->registry().Render());
    for (const auto& [key, value] : e.values) {
      const bool counter = key.find("_total") != std::string::npos ||
                           key.find("_bucket") != std::string::npos ||
                           key.find("_count") != std::string::npos;
      if (!counter) continue;
      auto it = before.find(key);
      if (it != before.end()) {
        EXPECT_GE(value, it->second) << key << " went down";
      }
      before[key] = value;
    }
  }
  stop = true;
  for (auto& w : writers) w.join();
  EXPECT_GT(before.at("valet_grants_total"), 0);
}

TEST(MetricsExposition, EscapesHelpAndLabelValues) {
  Registry r;
  r.AddCounter("x_total", "a \\ back\nslash", {{"l", "a\"b\\c\nd"}}).Add(2);
  const std::string text = r.Render();
  EXPECT_NE(text.find("# HELP x_total a \\\\ back\\nslash\n"), std::string::npos) << text;
  EXPECT_NE(text.find("x_total{l=\"a\\\"b\\\\c\\nd\"} 2\n"), std::string::npos) << text;
  Parse(text);
}

TEST(ServerMetrics, AuditRowsCountWhereTheyBelong) {
  ServerMetrics m;
  for (const char* kind : {"request", "grant", "request", "wait", "grant", "request", "deny",
                           "request", "wait", "withdraw", "deadlock", "quarantine"}) {
    m.CountAuditRow(Row(kind));
  }
  m.CountAuditRow(Row("exception", "state=start level=URGENT kind=OBSTRUCTION detail=ir=2"));
  m.CountAuditRow(Row("exception", "state=cleared level=URGENT kind=OBSTRUCTION"));
  m.CountAuditRow(Row("exception", "state=start level=FATAL kind=LOCALISATION_LOST"));
  m.CountAuditRow(Row("dispatch", "mission=to_parking reason=dropoff"));
  m.CountAuditRow(Row("mission_done", "mission=to_parking"));
  m.CountAuditRow(Row("dispatch_failed", "mission=to_pickup why=no path"));
  m.CountAuditRow(Row("dispatch", "mission=something_new"));
  const ParsedExposition e = Parse(m.registry().Render());
  EXPECT_EQ(e.values.at("valet_audit_rows_total"), 19);
  EXPECT_EQ(e.values.at("valet_reservation_requests_total"), 4);
  EXPECT_EQ(e.values.at("valet_grants_total"), 2);
  EXPECT_EQ(e.values.at("valet_reservation_outcomes_total{outcome=\"granted\"}"), 2);
  EXPECT_EQ(e.values.at("valet_reservation_outcomes_total{outcome=\"waited\"}"), 2);
  EXPECT_EQ(e.values.at("valet_reservation_outcomes_total{outcome=\"denied\"}"), 1);
  EXPECT_EQ(e.values.at("valet_reservation_outcomes_total{outcome=\"withdrawn\"}"), 1);
  EXPECT_EQ(e.values.at("valet_deadlocks_total"), 1);
  EXPECT_EQ(e.values.at("valet_lost_cars_total"), 1);
  EXPECT_EQ(e.values.at("valet_exceptions_total"), 2);  // starts only
  EXPECT_EQ(e.values.at("valet_obstructions_total{level=\"URGENT\"}"), 1);
  EXPECT_EQ(e.values.at("valet_obstructions_total{level=\"FATAL\"}"), 0);
  EXPECT_EQ(e.values.at("valet_missions_total{mission=\"to_parking\",outcome=\"started\"}"), 1);
  EXPECT_EQ(e.values.at("valet_missions_total{mission=\"to_parking\",outcome=\"done\"}"), 1);
  EXPECT_EQ(e.values.at("valet_missions_total{mission=\"to_pickup\",outcome=\"failed\"}"), 1);
  EXPECT_EQ(e.values.at("valet_missions_total{mission=\"other\",outcome=\"started\"}"), 1);
}

TEST(MetricsEndpoint, ServesMetricsOnlyAndRefusesBadAddresses) {
  Registry r;
  r.AddCounter("valet_things_total", "things").Add(3);
  for (const char* bad : {"9464", "127.0.0.1:", "127.0.0.1:x", "127.0.0.1:70000", ":9464"}) {
    auto e = metrics::MetricsEndpoint::Start(bad, r);
    ASSERT_FALSE(e.ok()) << bad;
    EXPECT_EQ(e.status().code(), Code::kInvalidArgument) << bad;
    EXPECT_NE(e.status().message().find("--metrics-listen"), std::string::npos);
  }
  auto e = metrics::MetricsEndpoint::Start("127.0.0.1:0", r);
  ASSERT_TRUE(e.ok()) << e.status().ToString();
  ASSERT_GT((*e)->port(), 0);
  httplib::Client client("127.0.0.1", (*e)->port());
  auto res = client.Get("/metrics");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  EXPECT_NE(res->body.find("valet_things_total 3\n"), std::string::npos) << res->body;
  EXPECT_EQ(client.Get("/other")->status, 404);
  auto taken = metrics::MetricsEndpoint::Start("127.0.0.1:" + std::to_string((*e)->port()), r);
  EXPECT_EQ(taken.status().code(), Code::kUnavailable);
}

TEST(ExpositionGrammar, RefusesWhatAScraperWouldRefuse) {
  EXPECT_FALSE(ParseExposition("x 1\n").ok());  // no TYPE
  EXPECT_FALSE(ParseExposition("# TYPE x gauge\nx 1\nx 2\n").ok());  // duplicate
  EXPECT_FALSE(ParseExposition("# TYPE x gauge\nx{a=b} 1\n").ok());  // unquoted label
  EXPECT_FALSE(ParseExposition("# TYPE x gauge\nx one\n").ok());
  EXPECT_FALSE(ParseExposition(
                   "# TYPE h histogram\nh_bucket{le=\"1\"} 2\nh_bucket{le=\"+Inf\"} 1\n"
                   "h_sum 1\nh_count 1\n")
                   .ok());  // not cumulative
  EXPECT_TRUE(ParseExposition("# TYPE h histogram\nh_bucket{le=\"1\"} 1\nh_bucket{le=\"+Inf\"} 2\n"
                              "h_sum 3\nh_count 2\n")
                  .ok());
}

}  // namespace
}  // namespace valet::testing
