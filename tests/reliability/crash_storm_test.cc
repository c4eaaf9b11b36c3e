// Crash storm (invariants 1, 2, 6, 7 against the real server): 16 car
// threads reserve, drive and release through Fleet while the server is
// killed with SIGKILL at random moments and restarted on the same database.
// After every kill: PRAGMA integrity_check is ok, the hash chain verifies,
// the audit log replays to exactly the holds table (which also proves no
// vertex was ever held twice), and every grant a car saw acknowledged is in
// the log. The cars reconnect, resync and carry on. The parking manager's
// pick-up queue (issue 16) holds, after every kill, exactly the requests an
// operator saw queued, in order: three requests name "ghost" cars that
// entered on lanes and vanished (lost, so never served).
//
// VALET_CRASH_STORM_KILLS sets the number of kills (default 20; scripts/crash-storm runs 100).
#include <gtest/gtest.h>
#include <grpcpp/grpcpp.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdlib>
#include <mutex>
#include <random>
#include <set>
#include <thread>

#include "server/audit/audit_replay.h"
#include "server/lot/lot_file.h"
#include "server/store/sqlite_store.h"
#include "tests/server/rpc/car_client.h"
#include "tests/server/rpc/server_process.h"
#include "tests/support/temp_dir.h"
#include "valet/v1/admin.grpc.pb.h"

namespace valet {
namespace {

using std::chrono::milliseconds;

// The server's address of the moment; cars wait here while it is down.
class Switchboard {
 public:
  void Publish(std::shared_ptr<grpc::Channel> channel) {
    std::lock_guard lock(mu_);
    channel_ = std::move(channel);
    ++generation_;
    cv_.notify_all();
  }
  void Down() {
    std::lock_guard lock(mu_);
    channel_.reset();
  }
  // The current channel, waiting (bounded) for one newer than `seen`.
  std::pair<std::shared_ptr<grpc::Channel>, int> Next(int seen, const std::atomic<bool>& stop) {
    std::unique_lock lock(mu_);
    cv_.wait_for(lock, milliseconds(200), [&] { return stop || (channel_ && generation_ > seen); });
    return {channel_, generation_};
  }
  void Wake() { cv_.notify_all(); }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  std::shared_ptr<grpc::Channel> channel_;
  int generation_ = 0;
};

// Grants acknowledged to cars, and a way to wait for progress.
class Ledgerbook {
 public:
  void Acknowledge(std::int64_t grant) {
    std::lock_guard lock(mu_);
    acknowledged_.insert(grant);
    cv_.notify_all();
  }
  std::set<std::int64_t> acknowledged() {
    std::lock_guard lock(mu_);
    return acknowledged_;
  }
  bool AwaitAtLeast(std::size_t n, milliseconds timeout) {
    std::unique_lock lock(mu_);
    return cv_.wait_for(lock, timeout, [&] { return acknowledged_.size() >= n; });
  }
  void Fail(std::string what) {
    std::lock_guard lock(mu_);
    failures_.push_back(std::move(what));
  }
  std::vector<std::string> failures() {
    std::lock_guard lock(mu_);
    return failures_;
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  std::set<std::int64_t> acknowledged_;
  std::vector<std::string> failures_;
};

// A server crash shows up as one of these; anything else is a real refusal.
bool ServerWentAway(const grpc::Status& s) {
  return s.error_code() == grpc::StatusCode::UNAVAILABLE ||
         s.error_code() == grpc::StatusCode::CANCELLED ||
         s.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED ||
         s.error_code() == grpc::StatusCode::ABORTED;  // our session did not survive
}

void RunCar(const std::string& car, std::int32_t start, const std::vector<std::int32_t>& targets,
            Switchboard& board, Ledgerbook& book, const std::atomic<bool>& stop,
            std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::int32_t at = start;
  int generation = 0;
  while (!stop) {
    auto [channel, gen] = board.Next(generation, stop);
    if (!channel) continue;
    generation = gen;
    testing::CarClient client(channel, car);
    grpc::Status opened = client.Open(at);
    if (!opened.ok()) {
      if (!ServerWentAway(opened)) book.Fail(car + " open at " + std::to_string(at) + ": " +
                                             opened.error_message());
      continue;
    }
    client.StartHeartbeats();
    at = client.welcome().vertex_id();
    // The grant it drives, and what of it is still claimed (rules.h F2): a
    // claimed vertex is entered only once the server hands it over.
    // (Welcome's grant.ahead lists only what it holds ahead, not its claims.)
    v1::Grant grant = client.welcome().grant();
    std::vector<std::int32_t> ahead;
    if (auto here = std::find(grant.path().begin(), grant.path().end(), at);
        here != grant.path().end()) {
      ahead.assign(here + 1, grant.path().end());
    }
    std::set<std::int32_t> claimed;
    auto adopt = [&](const v1::Grant& g) {
      grant = g;
      claimed.clear();
      for (const v1::Claim& c : g.claims()) claimed.insert(c.vertex_id());
    };
    adopt(grant);
    std::set<std::int32_t> behind;
    while (!stop) {
      if (ahead.empty() && behind.empty()) {
        // A cut grant's re-queued rest comes as a Navigate (F4): drive it.
        if (auto nav = client.Await([](const v1::ServerCommand& c) { return c.has_navigate(); },
                                    milliseconds(0))) {
          adopt(nav->navigate().grant());
          ahead.assign(grant.path().begin() + 1, grant.path().end());
          continue;
        }
        const std::int32_t target = targets[std::uniform_int_distribution<std::size_t>(
            0, targets.size() - 1)(rng)];
        if (target == at) continue;
        v1::ReservePathReply reply;
        grpc::Status r = client.ReserveTarget(target, /*wait=*/false, &reply, milliseconds(3000));
        if (r.ok()) {
          book.Acknowledge(reply.grant().grant_id());
          adopt(reply.grant());
          ahead.assign(grant.path().begin() + 1, grant.path().end());
        } else if (ServerWentAway(r)) {
          break;
        } else if (r.error_code() != grpc::StatusCode::FAILED_PRECONDITION) {
          book.Fail(car + " reserve: " + r.error_message());
        }
        continue;
      }
      if (!behind.empty()) {
        const std::int32_t v = *behind.begin();
        grpc::Status r = client.Release(v);
        if (r.ok()) {
          behind.erase(v);
          continue;
        }
        if (ServerWentAway(r)) break;
        book.Fail(car + " release " + std::to_string(v) + ": " + r.error_message());
        break;
      }
      const std::int32_t next = ahead.front();
      if (claimed.count(next) > 0) {
        if (auto cut = client.AwaitCleared(grant, next, milliseconds(10000))) {
          if (!cut->has_grant()) break;  // the server went away (or never handed it: reconnect)
          // It stops on the last vertex it holds; the rest may come back.
          ahead.erase(std::find(ahead.begin(), ahead.end(), cut->before()), ahead.end());
          continue;
        }
        claimed.erase(next);
      }
      grpc::Status r = client.Arrive(next);
      if (r.ok()) {
        behind.insert(at);
        at = next;
        ahead.erase(ahead.begin());
        continue;
      }
      if (ServerWentAway(r)) break;
      book.Fail(car + " arrive " + std::to_string(next) + ": " + r.error_message());
      break;
    }
    client.Cut();
  }
}

void ExpectConsistent(const std::string& db, const std::set<std::int64_t>& acknowledged,
                      const std::vector<std::int64_t>& queued, int kill) {
  SCOPED_TRACE("after kill " + std::to_string(kill));
  {
    auto store = SqliteStore::Open(db);
    ASSERT_TRUE(store.ok()) << store.status().ToString();
    auto integrity = (*store)->IntegrityCheck();
    ASSERT_TRUE(integrity.ok());
    EXPECT_EQ(*integrity, "ok");
    auto image = (*store)->Load();
    ASSERT_TRUE(image.ok()) << image.status().ToString();
    std::vector<std::int64_t> saved;
    for (const PickupRecord& p : image->manager.pickups) saved.push_back(p.pickup_id);
    EXPECT_EQ(saved, queued) << "the saved pick-up queue is not what the operator was told";
  }
  auto source = SqliteAuditSource::Open(db);
  ASSERT_TRUE(source.ok()) << source.status().ToString();
  auto verdict = VerifyAudit(**source);
  ASSERT_TRUE(verdict.ok()) << verdict.status().ToString();
  EXPECT_FALSE(verdict->chain_break) << *verdict->chain_break;
  for (const auto& v : verdict->violations) ADD_FAILURE() << v.what;
  for (const auto& d : verdict->holds_mismatch) ADD_FAILURE() << d;
  std::set<std::int64_t> committed;
  ASSERT_TRUE((*source)
                  ->ReadAudit({},
                              [&](const AuditRecord& r) {
                                if (r.kind == AuditKind::kGrant) committed.insert(*r.grant_id);
                                return true;
                              })
                  .ok());
  for (std::int64_t g : acknowledged) {
    EXPECT_TRUE(committed.count(g)) << "grant " << g << " was acknowledged to a car and is lost";
  }
}

TEST(CrashStorm, SigkillAtRandomMomentsLosesNothingAndCarsCarryOn) {
  const char* env = std::getenv("VALET_CRASH_STORM_KILLS");
  const int kills = env != nullptr ? std::atoi(env) : 20;
  const std::string lot_file = std::string(VALET_SOURCE_DIR) + "/lots/gen-200.toml";
  auto lot = LoadLotFile(lot_file);
  ASSERT_TRUE(lot.ok());
  std::vector<std::int32_t> targets;
  for (const Vertex& v : lot->vertices()) {
    if (v.role != Role::kNone) targets.push_back(v.id);
  }
  ASSERT_GE(targets.size(), 32u);

  testing::TempDir dir;
  const std::string db = dir.File("storm.db");
  auto start_server = [&](int k) {
    auto server = std::make_unique<testing::ServerProcess>(testing::ServerProcess::Options{
        lot_file, db, dir.File("server-" + std::to_string(k) + ".log"), {}});
    EXPECT_TRUE(server->Start()) << server->why();
    return server;
  };
  Switchboard board;
  Ledgerbook book;
  std::atomic<bool> stop{false};
  auto server = start_server(0);
  auto channel = grpc::CreateChannel(server->address(), grpc::InsecureChannelCredentials());
  board.Publish(channel);

  // Ghosts: cars that enter on a lane (degree 2 in gen-200, so traffic goes
  // around them) and vanish at once. A pick-up named for one waits forever.
  const std::vector<std::int32_t> ghost_lanes = {42, 163, 200};
  for (std::size_t i = 0; i < ghost_lanes.size(); ++i) {
    testing::CarClient ghost(channel, "ghost-" + std::to_string(i));
    ASSERT_TRUE(ghost.Open(ghost_lanes[i]).ok());
    ghost.Cut();
  }
  {
    auto admin = v1::Admin::NewStub(channel);
    const auto until = std::chrono::steady_clock::now() + milliseconds(20000);
    int lost = 0;
    while (lost < static_cast<int>(ghost_lanes.size()) &&
           std::chrono::steady_clock::now() < until) {
      grpc::ClientContext ctx;
      v1::ListCarsReply reply;
      ASSERT_TRUE(admin->ListCars(&ctx, {}, &reply).ok());
      lost = 0;
      for (const auto& c : reply.cars()) lost += c.state() == v1::CAR_LOST ? 1 : 0;
      if (lost < static_cast<int>(ghost_lanes.size())) std::this_thread::sleep_for(milliseconds(20));
    }
    ASSERT_EQ(lost, static_cast<int>(ghost_lanes.size()));
  }
  std::vector<std::int64_t> queued;  // pick-ups the operator was told are queued, in order

  constexpr int kCars = 16;
  std::vector<std::thread> cars;
  for (int i = 0; i < kCars; ++i) {
    cars.emplace_back(RunCar, "car-" + std::to_string(i), targets[static_cast<std::size_t>(i) * 2],
                      std::cref(targets), std::ref(board), std::ref(book), std::cref(stop),
                      static_cast<std::uint32_t>(100 + i));
  }
  std::mt19937 rng(2026);
  for (int k = 1; k <= kills && !::testing::Test::HasFailure(); ++k) {
    // Kill only after the cars made progress on this server, then at a random moment.
    const std::size_t want = book.acknowledged().size() +
                             std::uniform_int_distribution<std::size_t>(1, 20)(rng);
    ASSERT_TRUE(book.AwaitAtLeast(want, milliseconds(60000)))
        << "cars made no progress after restart " << k - 1 << "\n" << server->Log();
    if (queued.size() < ghost_lanes.size()) {
      auto admin = v1::Admin::NewStub(
          grpc::CreateChannel(server->address(), grpc::InsecureChannelCredentials()));
      grpc::ClientContext ctx;
      ctx.set_deadline(std::chrono::system_clock::now() + milliseconds(10000));
      v1::RequestPickupRequest request;
      request.set_car_id("ghost-" + std::to_string(queued.size()));
      v1::RequestPickupReply reply;
      grpc::Status asked = admin->RequestPickup(&ctx, request, &reply);
      ASSERT_TRUE(asked.ok()) << asked.error_message();
      ASSERT_TRUE(reply.queued());
      queued.push_back(reply.pickup_id());
    }
    std::this_thread::sleep_for(milliseconds(std::uniform_int_distribution<int>(0, 50)(rng)));
    const auto acknowledged = book.acknowledged();  // all answered before the kill
    board.Down();
    ASSERT_TRUE(server->Stop(SIGKILL, milliseconds(10000)).has_value());
    ExpectConsistent(db, acknowledged, queued, k);
    server = start_server(k);
    board.Publish(grpc::CreateChannel(server->address(), grpc::InsecureChannelCredentials()));
  }
  // The cars carry on after the last restart too.
  EXPECT_TRUE(book.AwaitAtLeast(book.acknowledged().size() + 5, milliseconds(60000)));
  stop = true;
  board.Wake();
  for (auto& t : cars) t.join();
  for (const auto& f : book.failures()) ADD_FAILURE() << f;
  const auto code = server->Stop(SIGTERM, milliseconds(20000));
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0) << server->Log();
  ExpectConsistent(db, book.acknowledged(), queued, kills + 1);
  std::cout << "[ storm ] " << kills << " SIGKILLs, " << book.acknowledged().size()
            << " acknowledged grants, all present\n";
}

}  // namespace
}  // namespace valet
