// Several valet-server processes on one PostgreSQL database (issue 17):
// exactly one is active; a standby answers NOT_SERVING / UNAVAILABLE naming
// the active; a frozen active (SIGSTOP past its lease) is replaced, and when
// it wakes its writes are refused by the database and it steps down; a
// database restart under load is ridden out by the active on its own.
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <chrono>
#include <fstream>
#include <thread>

#include "grpc/health/v1/health.grpc.pb.h"
#include "server/audit/audit_replay.h"
#include "server/store/open_store.h"
#include "server/store/pg_conn.h"
#include "tests/server/rpc/car_client.h"
#include "tests/support/pg_cluster.h"
#include "tests/support/process.h"
#include "tests/support/temp_dir.h"
#include "transport/client_channel.h"
#include "valet/v1/admin.grpc.pb.h"

namespace valet::testing {
namespace {

[[maybe_unused]] ::testing::Environment* const kPgCluster =
    ::testing::AddGlobalTestEnvironment(new PgClusterEnvironment);

using namespace std::chrono_literals;
namespace health = grpc::health::v1;

constexpr auto kLease = 1500ms;
// The take-over bounds are the documented ones in a plain build; under a
// sanitizer every valet-server (also instrumented) starts several times
// slower, so the bounds are checked with that much slack there.
#if defined(__SANITIZE_THREAD__) || defined(__SANITIZE_ADDRESS__)
constexpr int kSlowdown = 4;
#else
constexpr int kSlowdown = 1;
#endif
constexpr auto kWait = 30s;  // only a failing test waits this long

// True once the kernel reports `pid` stopped (state T in /proc/PID/stat).
bool WaitUntilStopped(pid_t pid) {
  const auto until = std::chrono::steady_clock::now() + kWait;
  while (std::chrono::steady_clock::now() < until) {
    std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
    std::string line;
    std::getline(stat, line);
    const auto paren = line.rfind(')');
    if (paren != std::string::npos && paren + 2 < line.size() && line[paren + 2] == 'T') return true;
    std::this_thread::sleep_for(1ms);
  }
  return false;
}

class HaTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string why;
    cluster_ = PgClusterEnvironment::Get(&why);
    ASSERT_NE(cluster_, nullptr) << why;
    uri_ = cluster_->CreateDatabase(&why);
    ASSERT_FALSE(uri_.empty()) << why;
    // seed-16 with a heartbeat timeout long enough that test cars need none.
    lot_ = dir_.Write("lot.toml",
                      "name = \"seed-16\"\ngraph = \"" + std::string(VALET_SOURCE_DIR) +
                          "/lots/seed-16.graph\"\n[roles]\ndropoff = [1]\npickup = [4]\n"
                          "charging = [13, 16]\nparking = [2, 3, 5, 8, 9, 12, 14, 15]\n"
                          "[policy]\nheartbeat_timeout_s = 3600.0\n")
               .string();
  }

  void TearDown() override {
    if (HasFailure()) {
      for (std::size_t i = 0; i < servers_.size(); ++i) {
        if (servers_[i]) std::cerr << "---- valet-server " << i << " stderr\n" << servers_[i]->Log();
      }
    }
    servers_.clear();
  }

  // A valet-server on the database; `prefix`: the first stdout line it must print.
  ChildProcess* StartServer(const std::string& prefix, std::chrono::milliseconds lease = kLease) {
    std::string why;
    auto child = ChildProcess::Start(
        {.binary = VALET_SERVER_BIN,
         .args = {"--listen", "127.0.0.1:0", "--db", uri_, "--lot", lot_, "--lease-ms",
                  std::to_string(lease.count()), "--drain-timeout-ms", "500"},
         .listening_prefix = prefix,
         .timeout = kWait},
        &why);
    EXPECT_TRUE(child) << why;
    servers_.push_back(std::move(child));
    return servers_.back().get();
  }

  static std::shared_ptr<grpc::Channel> Channel(const std::string& address) {
    return grpc::CreateChannel(address, grpc::InsecureChannelCredentials());
  }

  static health::HealthCheckResponse::ServingStatus Health(const std::string& address,
                                                           const std::string& service) {
    auto stub = health::Health::NewStub(Channel(address));
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + 5s);
    health::HealthCheckRequest req;
    req.set_service(service);
    health::HealthCheckResponse resp;
    const grpc::Status s = stub->Check(&ctx, req, &resp);
    return s.ok() ? resp.status() : health::HealthCheckResponse::UNKNOWN;
  }

  static grpc::Status Block(const std::string& address, std::int32_t vertex, bool block,
                            std::chrono::milliseconds deadline = 5s) {
    auto stub = v1::Admin::NewStub(Channel(address));
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + deadline);
    if (block) {
      v1::BlockVertexRequest req;
      req.set_vertex_id(vertex);
      req.set_reason("ha test");
      v1::BlockVertexReply reply;
      return stub->BlockVertex(&ctx, req, &reply);
    }
    v1::UnblockVertexRequest req;
    req.set_vertex_id(vertex);
    req.set_reason("ha test");
    v1::UnblockVertexReply reply;
    return stub->UnblockVertex(&ctx, req, &reply);
  }

  std::int64_t Count(const std::string& sql) {
    auto db = pg::Connection::Open(uri_);
    EXPECT_TRUE(db.ok()) << db.status().ToString();
    if (!db.ok()) return -1;
    auto rows = db->Query(sql);
    EXPECT_TRUE(rows.ok()) << rows.status().ToString();
    return rows.ok() ? rows->Int(0, 0) : -1;
  }

  // Chain, replay and holds table agree.
  void ExpectAuditConsistent() {
    auto source = OpenAuditSource(uri_);
    ASSERT_TRUE(source.ok()) << source.status().ToString();
    auto verdict = VerifyAudit(**source);
    ASSERT_TRUE(verdict.ok()) << verdict.status().ToString();
    EXPECT_FALSE(verdict->chain_break) << *verdict->chain_break;
    for (const auto& v : verdict->violations) ADD_FAILURE() << v.what;
    for (const auto& d : verdict->holds_mismatch) ADD_FAILURE() << d;
  }

  PgCluster* cluster_ = nullptr;
  TempDir dir_;
  std::string uri_;
  std::string lot_;
  std::vector<std::unique_ptr<ChildProcess>> servers_;
  std::size_t listened_[3] = {1, 0, 0};  // "listening on" lines seen per storm server
};

TEST_F(HaTest, AStandbyIsNotServingAndNamesTheActive) {
  ChildProcess* a = StartServer("valet-server listening on ");
  ASSERT_NE(a, nullptr);
  ChildProcess* b = StartServer("valet-server standby on ");
  ASSERT_NE(b, nullptr);
  EXPECT_EQ(Health(a->address(), "valet.v1.Fleet"), health::HealthCheckResponse::SERVING);
  EXPECT_EQ(Health(b->address(), "valet.v1.Fleet"), health::HealthCheckResponse::NOT_SERVING);
  EXPECT_EQ(Health(b->address(), "valet.v1.Admin"), health::HealthCheckResponse::NOT_SERVING);
  const grpc::Status refused = Block(b->address(), 9, true);
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::UNAVAILABLE) << refused.error_message();
  EXPECT_NE(refused.error_message().find("the active is at " + a->address()), std::string::npos)
      << refused.error_message();
  CarClient car(Channel(b->address()), "car-1");
  const grpc::Status hello = car.Open(5);
  EXPECT_EQ(hello.error_code(), grpc::StatusCode::UNAVAILABLE) << hello.error_message();
  EXPECT_EQ(Count("SELECT count(*) FROM holds"), 0) << "the standby wrote nothing";

  // A clean stop of the active releases the lease: the standby takes over
  // at its next poll, well inside one lease.
  const auto stopped = std::chrono::steady_clock::now();
  ASSERT_EQ(a->Stop(SIGTERM, kWait), std::optional<int>(0));
  ASSERT_TRUE(b->WaitForStdout("valet-server listening on " + b->address(), kWait));
  EXPECT_LT(std::chrono::steady_clock::now() - stopped, kSlowdown * kLease);
  EXPECT_EQ(Health(b->address(), "valet.v1.Fleet"), health::HealthCheckResponse::SERVING);
  EXPECT_TRUE(Block(b->address(), 9, true).ok());
}

TEST_F(HaTest, AFrozenActiveIsReplacedAndFencedWhenItWakes) {
  ChildProcess* a = StartServer("valet-server listening on ");
  ASSERT_NE(a, nullptr);
  ChildProcess* b = StartServer("valet-server standby on ");
  ASSERT_NE(b, nullptr);
  const std::string a_address = a->address();
  const std::string b_address = b->address();

  // An acknowledged grant on A.
  CarClient car1(Channel(a_address), "car-1");
  ASSERT_TRUE(car1.Open(5).ok());
  v1::ReservePathReply granted;
  ASSERT_TRUE(car1.ReservePath({5, 6, 10, 13}, false, &granted, 20s).ok());
  ASSERT_TRUE(granted.has_grant());

  ASSERT_EQ(kill(a->pid(), SIGSTOP), 0);
  const auto frozen = std::chrono::steady_clock::now();
  // kill() returns before the stop: on a loaded machine A's threads may run
  // on for a few ms, and a call it answered then would be a legitimate one.
  ASSERT_TRUE(WaitUntilStopped(a->pid()));
  // A call that reaches the frozen A: it can only be answered after A wakes.
  std::atomic<int> late_code{-1};
  std::string late_message;
  std::thread late([&] {
    // Long enough to be answered by the woken A, not by the deadline.
    const grpc::Status s = Block(a_address, 9, true, 60s);
    late_message = s.error_message();
    late_code = s.error_code();
  });
  ASSERT_TRUE(b->WaitForStdout("valet-server listening on " + b_address, kWait));
  const auto took_over = std::chrono::steady_clock::now() - frozen;
  std::cout << "[ ha ] take-over after SIGSTOP: "
            << std::chrono::duration_cast<std::chrono::milliseconds>(took_over).count()
            << " ms (lease " << kLease.count() << " ms)\n";
  // The documented bound: one lease plus a quarter of it for the poll, plus
  // the new active's start.
  EXPECT_LT(took_over, kSlowdown * 2 * kLease);

  // B has A's committed state: car-1's grant blocks a conflicting one.
  CarClient car2(Channel(b_address), "car-2");
  ASSERT_TRUE(car2.Open(15).ok());
  v1::ReservePathReply conflict;
  const grpc::Status blocked = car2.ReservePath({15, 11, 10}, false, &conflict, 20s);
  EXPECT_FALSE(blocked.ok() && conflict.has_grant()) << "vertex 10 is car-1's";
  v1::ReservePathReply free_path;
  ASSERT_TRUE(car2.ReservePath({15, 11, 16}, false, &free_path, 20s).ok());
  ASSERT_TRUE(free_path.has_grant()) << "B grants";

  ASSERT_EQ(kill(a->pid(), SIGCONT), 0);
  ASSERT_TRUE(a->WaitForLog("event=step_down", kWait)) << a->Log();
  // The database refused A's renewal, naming the new holder.
  EXPECT_NE(a->Log().find("event=lease_lost epoch=1 why=\"lease epoch 1 is lost: the database has "
                          "epoch 2 held by " + b_address),
            std::string::npos)
      << a->Log();
  ASSERT_TRUE(a->WaitForStdout("valet-server standby on " + a_address, kWait));
  late.join();
  // Whichever came first — the fence in the database or the step-down —
  // the late call did not succeed and left nothing behind.
  EXPECT_NE(late_code.load(), 0) << late_message;
  std::cout << "[ ha ] the frozen active's late call: code " << late_code.load() << " \""
            << late_message << "\"\n";
  EXPECT_EQ(Count("SELECT count(*) FROM holds WHERE holder = '#operator'"), 0);
  EXPECT_EQ(Count("SELECT count(*) FROM audit WHERE kind = 'block'"), 0);

  // A is a standby naming B now.
  const grpc::Status refused = Block(a_address, 9, true);
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::UNAVAILABLE) << refused.error_message();
  EXPECT_NE(refused.error_message().find("the active is at " + b_address), std::string::npos)
      << refused.error_message();
  EXPECT_EQ(Health(a_address, "valet.v1.Fleet"), health::HealthCheckResponse::NOT_SERVING);
  ExpectAuditConsistent();
}

// A client given every server ("B,A": the standby first) reaches the active,
// and after a hand-over the same channel reaches the new one by itself.
TEST_F(HaTest, AClientWithAnAddressListFollowsTheActive) {
  ChildProcess* a = StartServer("valet-server listening on ");
  ASSERT_NE(a, nullptr);
  ChildProcess* b = StartServer("valet-server standby on ");
  ASSERT_NE(b, nullptr);
  const std::string list = b->address() + "," + a->address();
  auto channel = transport::OpenChannel(list, transport::ClientTlsPem{});
  auto admin = v1::Admin::NewStub(channel);
  auto block = [&](bool on) {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + 5s);
    ctx.set_wait_for_ready(true);  // until the health check found the active
    if (on) {
      v1::BlockVertexRequest req;
      req.set_vertex_id(9);
      req.set_reason("ha test");
      v1::BlockVertexReply reply;
      return admin->BlockVertex(&ctx, req, &reply);
    }
    v1::UnblockVertexRequest req;
    req.set_vertex_id(9);
    req.set_reason("ha test");
    v1::UnblockVertexReply reply;
    return admin->UnblockVertex(&ctx, req, &reply);
  };
  const grpc::Status first = block(true);
  ASSERT_TRUE(first.ok()) << first.error_message();
  EXPECT_TRUE(a->WaitForLog("event=block ", kWait)) << "the active served it";

  ASSERT_EQ(a->Stop(SIGTERM, kWait), std::optional<int>(0));
  ASSERT_TRUE(b->WaitForStdout("valet-server listening on " + b->address(), kWait));
  const auto until = std::chrono::steady_clock::now() + kWait;
  grpc::Status second;
  do {
    second = block(false);
  } while (!second.ok() && std::chrono::steady_clock::now() < until);
  ASSERT_TRUE(second.ok()) << second.error_message();
  EXPECT_TRUE(b->WaitForLog("event=unblock ", kWait)) << "the new active served it";
  ExpectAuditConsistent();
}

// The failover storm, server side: three servers on one database, an
// operator toggling a block through a channel over all three, and the
// active SIGKILLed 20 times (VALET_HA_STORM_KILLS overrides), restarted as
// a standby each time. After every kill a standby is SERVING within the
// bound; at the end every acknowledged toggle is in the log and the chain,
// the replay and the holds table agree.
TEST_F(HaTest, FailoverStorm_KillTheActiveRepeatedly) {
  int kills = 20;
  if (const char* env = std::getenv("VALET_HA_STORM_KILLS")) kills = std::atoi(env);
  constexpr auto kStormLease = 1000ms;
  std::vector<ChildProcess*> servers;
  servers.push_back(StartServer("valet-server listening on ", kStormLease));
  servers.push_back(StartServer("valet-server standby on ", kStormLease));
  servers.push_back(StartServer("valet-server standby on ", kStormLease));
  for (ChildProcess* s : servers) ASSERT_NE(s, nullptr);
  std::vector<std::string> addresses;
  for (ChildProcess* s : servers) addresses.push_back(s->address());
  const std::string list = addresses[0] + "," + addresses[1] + "," + addresses[2];

  std::atomic<bool> stop{false};
  std::atomic<int> acked_blocks{0}, acked_unblocks{0}, refused_other{0};
  std::string other;
  std::thread load([&] {
    auto channel = transport::OpenChannel(list, transport::ClientTlsPem{});
    auto admin = v1::Admin::NewStub(channel);
    bool blocked = false;
    while (!stop) {
      grpc::ClientContext ctx;
      ctx.set_deadline(std::chrono::system_clock::now() + 2s);
      ctx.set_wait_for_ready(true);
      grpc::Status s;
      if (!blocked) {
        v1::BlockVertexRequest req;
        req.set_vertex_id(9);
        req.set_reason("storm");
        v1::BlockVertexReply reply;
        s = admin->BlockVertex(&ctx, req, &reply);
      } else {
        v1::UnblockVertexRequest req;
        req.set_vertex_id(9);
        req.set_reason("storm");
        v1::UnblockVertexReply reply;
        s = admin->UnblockVertex(&ctx, req, &reply);
      }
      if (s.ok()) {
        (blocked ? acked_unblocks : acked_blocks)++;
        blocked = !blocked;
      } else if (s.error_code() == grpc::StatusCode::FAILED_PRECONDITION) {
        blocked = !blocked;  // a commit whose answer died with its server landed
      } else if (s.error_code() != grpc::StatusCode::UNAVAILABLE &&
                 s.error_code() != grpc::StatusCode::DEADLINE_EXCEEDED &&
                 s.error_code() != grpc::StatusCode::CANCELLED &&
                 s.error_code() != grpc::StatusCode::ABORTED) {
        ++refused_other;
        other = s.error_message();
      }
    }
  });

  std::vector<double> takeover_ms;
  std::size_t active = 0;
  for (int k = 0; k < kills; ++k) {
    // Some acknowledged traffic on this active first.
    const int before = acked_blocks + acked_unblocks;
    const auto until = std::chrono::steady_clock::now() + kWait;
    while (acked_blocks + acked_unblocks < before + 3 && std::chrono::steady_clock::now() < until) {
      std::this_thread::sleep_for(5ms);
    }
    ASSERT_GE(acked_blocks + acked_unblocks, before + 3) << "no progress before kill " << k;
    const std::size_t killed = active;
    ASSERT_EQ(kill(servers[killed]->pid(), SIGKILL), 0);
    const auto died = std::chrono::steady_clock::now();
    // Whichever standby takes it prints its listening line.
    std::optional<std::size_t> next;
    while (!next && std::chrono::steady_clock::now() < died + kWait) {
      for (std::size_t i = 0; i < servers.size(); ++i) {
        if (i != killed &&
            servers[i]->WaitForStdout("valet-server listening on " + addresses[i], 5ms)) {
          // Only a line printed after this kill counts: count the lines.
          const std::string out = servers[i]->Stdout();
          std::size_t lines = 0;
          for (std::size_t at = out.find("listening on"); at != std::string::npos;
               at = out.find("listening on", at + 1)) {
            ++lines;
          }
          if (lines > listened_[i]) {
            listened_[i] = lines;
            next = i;
          }
        }
      }
    }
    ASSERT_TRUE(next) << "no standby took over after kill " << k;
    takeover_ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - died).count());
    const double bound_ms = kSlowdown * 2.0 * static_cast<double>(kStormLease.count());
    EXPECT_LT(takeover_ms.back(), bound_ms) << "kill " << k;
    active = *next;
    // The killed one comes back as a standby on its address.
    servers_[killed].reset();
    std::string why;
    auto again = ChildProcess::Start(
        {.binary = VALET_SERVER_BIN,
         .args = {"--listen", addresses[killed], "--db", uri_, "--lot", lot_, "--lease-ms",
                  std::to_string(kStormLease.count()), "--drain-timeout-ms", "500"},
         .listening_prefix = "valet-server standby on ",
         .timeout = kWait},
        &why);
    ASSERT_TRUE(again) << why;
    servers_[killed] = std::move(again);
    servers[killed] = servers_[killed].get();
    listened_[killed] = 0;
  }
  stop = true;
  load.join();
  std::sort(takeover_ms.begin(), takeover_ms.end());
  std::cout << "[ ha ] storm: " << kills << " SIGKILLs, take-over p50 "
            << takeover_ms[takeover_ms.size() / 2] << " ms, max " << takeover_ms.back()
            << " ms (lease " << kStormLease.count() << " ms); " << acked_blocks << " blocks and "
            << acked_unblocks << " unblocks acknowledged\n";
  EXPECT_EQ(refused_other.load(), 0) << other;
  EXPECT_GE(Count("SELECT count(*) FROM audit WHERE kind = 'block'"), acked_blocks.load());
  EXPECT_GE(Count("SELECT count(*) FROM audit WHERE kind = 'unblock'"), acked_unblocks.load());
  EXPECT_LE(Count("SELECT count(*) FROM holds WHERE vertex_id = 9"), 1);
  ExpectAuditConsistent();
}

// pg_ctl restart while an operator toggles a block as fast as it can: calls
// fail UNAVAILABLE while the database is down, none acknowledged is lost, and
// the active serves again without help.
TEST_F(HaTest, TheActiveRidesOutADatabaseRestart) {
  ChildProcess* a = StartServer("valet-server listening on ", 10s);
  ASSERT_NE(a, nullptr);
  std::atomic<bool> stop{false};
  std::atomic<int> acknowledged{0}, failed_unavailable{0}, failed_other{0};
  std::atomic<int> acked_blocks{0}, acked_unblocks{0};
  std::string other;
  std::thread load([&] {
    bool blocked = false;
    while (!stop) {
      const grpc::Status s = Block(a->address(), 9, !blocked);
      if (s.ok()) {
        ++acknowledged;
        (blocked ? acked_unblocks : acked_blocks)++;
        blocked = !blocked;
      } else if (s.error_code() == grpc::StatusCode::UNAVAILABLE) {
        ++failed_unavailable;
        std::this_thread::sleep_for(20ms);
      } else if (s.error_code() == grpc::StatusCode::FAILED_PRECONDITION) {
        // A commit whose answer was lost with the connection may have
        // landed: the vertex is already as asked. Take the database's word.
        blocked = !blocked;
      } else {
        ++failed_other;
        other = s.error_message();
      }
    }
  });
  auto wait_for_acks = [&](int more) {
    const int target = acknowledged + more;
    const auto until = std::chrono::steady_clock::now() + kWait;
    while (acknowledged < target && std::chrono::steady_clock::now() < until) {
      std::this_thread::sleep_for(10ms);
    }
    return acknowledged >= target;
  };
  ASSERT_TRUE(wait_for_acks(10));
  std::string why;
  ASSERT_TRUE(cluster_->RestartServer(&why)) << why;
  EXPECT_TRUE(wait_for_acks(10)) << "the active did not serve again after the restart";
  stop = true;
  load.join();
  std::cout << "[ ha ] restart: " << acknowledged << " acknowledged, " << failed_unavailable
            << " UNAVAILABLE while down\n";
  EXPECT_EQ(failed_other.load(), 0) << other;
  EXPECT_GE(failed_unavailable.load(), 1) << "no call saw the database down";
  // Every acknowledged block and unblock is in the log (more may be: a
  // commit whose answer was lost).
  EXPECT_GE(Count("SELECT count(*) FROM audit WHERE kind = 'block'"), acked_blocks.load());
  EXPECT_GE(Count("SELECT count(*) FROM audit WHERE kind = 'unblock'"), acked_unblocks.load());
  EXPECT_EQ(a->Log().find("event=step_down"), std::string::npos) << "a short outage keeps the lease";
  ExpectAuditConsistent();
}

}  // namespace
}  // namespace valet::testing
