// SIGTERM under load (issue 21): a thousand synthetic cars, each a Fleet.Drive
// stream on its own vertex of gen-10000 with battery 0.90 (three of them on
// charging stations: charged at once and sent to parking), a pose every
// 100 ms; SIGTERM at a random moment — while the cars connect, or some time
// after the last one did. Every time the server must exit 0 within the drain
// timeout plus the documented bound, and write at most one dispatch_failed
// per car and cause. Half the cars half-close when told `shutdown`; the rest
// keep their streams open, so the drain runs to its timeout and cuts them.
//
// VALET_DRAIN_SWARM_RUNS sets the number of runs (default 3; scripts/drain-storm
// runs the 20), VALET_DRAIN_SWARM_CARS the cars (default 1000),
// VALET_DRAIN_SWARM_SEED the random moments (printed by every run).
#include <gtest/gtest.h>
#include <signal.h>

#include <cstdlib>
#include <iostream>
#include <random>
#include <set>

#include "server/audit/audit_replay.h"
#include "server/store/sqlite_store.h"
#include "tests/server/rpc/drive_swarm.h"
#include "tests/server/rpc/server_process.h"
#include "tests/support/temp_dir.h"

namespace valet::testing {
namespace {

using std::chrono::milliseconds;

constexpr milliseconds kDrainTimeout{1000};
// docs/operating.md: the process ends within the drain timeout plus 1 s.
constexpr milliseconds kDrainBound{1000};

int EnvInt(const char* name, int fallback) {
  const char* text = std::getenv(name);
  return text == nullptr || *text == '\0' ? fallback : std::atoi(text);
}

void ExpectAuditSound(const std::string& db) {
  auto source = SqliteAuditSource::Open(db);
  ASSERT_TRUE(source.ok()) << source.status().ToString();
  auto verdict = VerifyAudit(**source);
  ASSERT_TRUE(verdict.ok()) << verdict.status().ToString();
  EXPECT_FALSE(verdict->chain_break) << *verdict->chain_break;
  for (const auto& v : verdict->violations) ADD_FAILURE() << "seq " << v.seq << ": " << v.what;
  std::set<std::string> causes;
  AuditQuery q;
  q.kind = AuditKind::kDispatchFailed;
  ASSERT_TRUE((*source)->ReadAudit(q, [&](const AuditRecord& r) {
    EXPECT_TRUE(causes.insert(r.car_id.value_or("-") + " " + r.detail).second)
        << "a second dispatch_failed for the same car and cause: " << r.detail;
    return true;
  }).ok());
}

TEST(DrainSwarm, SigtermAtRandomMomentsUnderAThousandStreamsEndsWithinTheBound) {
  const int runs = EnvInt("VALET_DRAIN_SWARM_RUNS", 3);
  const int cars = EnvInt("VALET_DRAIN_SWARM_CARS", 1000);
  const auto seed = static_cast<std::uint32_t>(EnvInt("VALET_DRAIN_SWARM_SEED", std::random_device{}()));
  std::cout << "seed " << seed << " (VALET_DRAIN_SWARM_SEED), " << runs << " runs, " << cars
            << " cars\n";
  std::mt19937 random(seed);
  for (int run = 1; run <= runs && !::testing::Test::HasFailure(); ++run) {
    TempDir dir;
    ServerProcess server({std::string(VALET_SOURCE_DIR) + "/lots/gen-10000.toml",
                          dir.File("valet.db"),
                          dir.File("server.log"),
                          {"--dropoff", "auto", "--drain-timeout-ms",
                           std::to_string(kDrainTimeout.count())}});
    ASSERT_TRUE(server.Start()) << server.why();
    DriveSwarm swarm({server.address(), cars});
    const auto connecting = std::chrono::steady_clock::now();
    swarm.Start();
    // The moment: after a random number of welcomes, or a random while
    // after the last one.
    const bool while_connecting = std::uniform_int_distribution<int>(0, 1)(random) == 0;
    const int welcomes = while_connecting ? std::uniform_int_distribution<int>(1, cars)(random) : cars;
    const milliseconds later{while_connecting ? 0 : std::uniform_int_distribution<int>(0, 1500)(random)};
    ASSERT_TRUE(swarm.Await(swarm.counts().welcomed, welcomes, milliseconds(120000)))
        << "run " << run << ": " << swarm.counts().welcomed << " of " << welcomes
        << " cars welcomed\n" << server.Log();
    const auto welcomed_after = std::chrono::steady_clock::now() - connecting;
    std::this_thread::sleep_for(later);  // a random moment, not a wait for an event

    const auto sigterm = std::chrono::steady_clock::now();
    ASSERT_EQ(kill(server.pid(), SIGTERM), 0);
    const auto code = server.AwaitExit(kDrainTimeout + kDrainBound + std::chrono::seconds(20));
    const auto took = std::chrono::duration_cast<milliseconds>(std::chrono::steady_clock::now() -
                                                               sigterm);
    std::cout << "run " << run << ": SIGTERM after " << swarm.counts().welcomed << " welcomes ("
              << std::chrono::duration_cast<milliseconds>(welcomed_after).count() << " ms) + "
              << later.count() << " ms; exit "
              << (code ? std::to_string(*code) : std::string("none")) << " after " << took.count()
              << " ms; " << swarm.counts().told_shutdown << " told shutdown, "
              << swarm.counts().poses << " poses" << std::endl;
    ASSERT_TRUE(code.has_value()) << "run " << run << ": no exit\n" << server.Log();
    EXPECT_EQ(*code, 0) << server.Log();
    EXPECT_LT(took, kDrainTimeout + kDrainBound) << "run " << run;
    const std::string log = server.Log();
    EXPECT_EQ(log.find("drain_overrun"), std::string::npos) << log;
    ExpectAuditSound(dir.File("valet.db"));
  }
}

}  // namespace
}  // namespace valet::testing
