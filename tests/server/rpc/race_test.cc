// Many cars racing for overlapping paths through a real server: no vertex is
// ever granted to two cars at once — checked live from the grant replies and
// afterwards by replaying the audit log (TearDown) — FIFO among conflicting
// waiters, and a non-conflicting request is not held up by them.
#include <algorithm>
#include <atomic>
#include <future>
#include <random>
#include <set>

#include "server/lot/lot_file.h"
#include "tests/server/rpc/rpc_fixture.h"

namespace valet::testing {
namespace {

// Who the test believes holds each vertex, from grant replies. A car drops a
// vertex from the model before it asks the server to release it, and adds
// vertices only after the server granted them, so a vertex the model shows
// as another car's while being granted means the server granted it twice.
class HoldModel {
 public:
  // A claimed vertex (rules.h F2) is not the car's until it is handed over.
  std::string Grant(const std::string& car, const v1::Grant& g) {
    std::lock_guard lock(mu_);
    std::set<int> claimed;
    for (const v1::Claim& c : g.claims()) claimed.insert(c.vertex_id());
    for (int i = 1; i < g.path_size(); ++i) {
      if (claimed.count(g.path(i)) > 0) continue;
      auto it = holder_.find(g.path(i));
      if (it != holder_.end() && it->second != car) {
        return "vertex " + std::to_string(g.path(i)) + " granted to " + car + " while " +
               it->second + " holds it";
      }
    }
    for (int v : g.path()) {
      if (claimed.count(v) == 0) holder_[v] = car;
    }
    return "";
  }
  // A claim handed over (a Cleared command): the car ahead must have left.
  std::string Cleared(const std::string& car, int vertex) {
    std::lock_guard lock(mu_);
    auto it = holder_.find(vertex);
    if (it != holder_.end() && it->second != car) {
      return "vertex " + std::to_string(vertex) + " handed to " + car + " while " + it->second +
             " holds it";
    }
    holder_[vertex] = car;
    return "";
  }
  void Drop(const std::string& car, int vertex) {
    std::lock_guard lock(mu_);
    auto it = holder_.find(vertex);
    if (it != holder_.end() && it->second == car) holder_.erase(it);
  }
  void Stand(const std::string& car, int vertex) {
    std::lock_guard lock(mu_);
    holder_[vertex] = car;
  }

 private:
  std::mutex mu_;
  std::map<int, std::string> holder_;
};

struct RaceResult {
  int grants = 0;
  int timeouts = 0;
  std::vector<std::string> violations;
};

// The vertices of `targets` nobody holds right now. Cars pick free targets
// as the parking manager would; a target taken meanwhile makes them wait.
std::vector<int> FreeTargets(v1::Admin::Stub& admin, const std::vector<int>& targets) {
  grpc::ClientContext ctx;
  v1::ListVerticesReply reply;
  if (!admin.ListVertices(&ctx, {}, &reply).ok()) return targets;
  std::set<int> wanted(targets.begin(), targets.end());
  std::vector<int> out;
  for (const auto& v : reply.vertices()) {
    if (v.state() == v1::VERTEX_FREE && wanted.count(v.vertex_id())) out.push_back(v.vertex_id());
  }
  return out.empty() ? targets : out;
}

// One car per start vertex, one client thread each, each making up to
// `attempts` reservations to random free targets from `targets` (even cars
// wait up to 300 ms, odd cars fail fast and retry) and driving every grant
// vertex by vertex, and every grant the parking manager sends them. A
// fail-fast call gets a deadline far beyond its answer time: on a loaded
// two-core machine a gen-1000 reservation can take longer than 300 ms to be
// planned, and such a deadline measured the machine, not the ledger. Waits
// may end in DEADLINE_EXCEEDED: cars waiting for each other's vertices can
// block one another until a deadline; this test is about exclusivity.
//
// Every car makes `attempts` reservations, and the cars go on (up to ten
// times as many) until `min_grants` were granted in all: how many requests
// conflict depends on how the threads interleave on a loaded machine, and
// the exclusivity check needs real grants to mean something.
RaceResult Race(const std::shared_ptr<grpc::Channel>& channel, const std::vector<int>& starts,
                const std::vector<int>& targets, int attempts, int min_grants) {
  auto admin = v1::Admin::NewStub(channel);
  HoldModel model;
  std::vector<std::unique_ptr<CarClient>> cars;
  for (std::size_t i = 0; i < starts.size(); ++i) {
    auto car = std::make_unique<CarClient>(channel, "car-" + std::to_string(i));
    EXPECT_TRUE(car->Open(starts[i]).ok());
    car->StartHeartbeats();  // waits can outlast the heartbeat timeout
    model.Stand(car->car_id(), starts[i]);
    cars.push_back(std::move(car));
  }
  std::mutex mu;
  RaceResult result;
  std::atomic<bool> go{false};
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < cars.size(); ++i) {
    threads.emplace_back([&, i] {
      CarClient& car = *cars[i];
      std::mt19937 rng(static_cast<unsigned>(i) * 7919u + 1u);
      while (!go.load()) std::this_thread::yield();
      int here = starts[i];
      const bool wait = i % 2 == 0;
      auto enough = [&] {
        std::lock_guard lock(mu);
        return result.grants >= min_grants;
      };
      // Drives a grant vertex by vertex, as a car must, checking it first
      // against the model; returns where the car ends up.
      auto drive = [&](const v1::Grant& g) {
        {
          std::lock_guard lock(mu);
          ++result.grants;
          if (std::string bad = model.Grant(car.car_id(), g); !bad.empty()) {
            result.violations.push_back(bad);
          }
        }
        for (int k = 1; k < g.path_size(); ++k) {
          const bool claimed =
              std::any_of(g.claims().begin(), g.claims().end(),
                          [&](const v1::Claim& c) { return c.vertex_id() == g.path(k); });
          if (claimed) {
            // Pipelined (rules.h F3): it waits on the vertex before until the
            // car ahead has left this one, or stops there when it is cut.
            if (auto cut = car.AwaitCleared(g, g.path(k))) {
              for (int j = k; j < g.path_size(); ++j) model.Drop(car.car_id(), g.path(j));
              if (!cut->has_grant()) {
                std::lock_guard again(mu);
                result.violations.push_back(car.car_id() + " was never handed " +
                                            std::to_string(g.path(k)));
              }
              return g.path(k - 1);  // a re-queued rest comes as a Navigate
            }
            std::lock_guard again(mu);
            if (std::string bad = model.Cleared(car.car_id(), g.path(k)); !bad.empty()) {
              result.violations.push_back(bad);
            }
          }
          grpc::Status arrived = car.Arrive(g.path(k));
          model.Drop(car.car_id(), g.path(k - 1));
          grpc::Status left = car.Release(g.path(k - 1));
          if (!arrived.ok() || !left.ok()) {
            std::lock_guard again(mu);
            result.violations.push_back(car.car_id() + " could not drive its grant: " +
                                        arrived.error_message() + left.error_message());
          }
        }
        return g.path(g.path_size() - 1);
      };
      for (int attempt = 0; attempt < 10 * attempts && (attempt < attempts || !enough());
           ++attempt) {
        // The parking manager moves a standing car aside when a waiting car
        // needs its vertex (make_room): a live car drives that Navigate
        // before it asks for anything of its own (it holds that grant).
        if (auto sent = car.Await([](const v1::ServerCommand& c) { return c.has_navigate(); },
                                  0ms)) {
          here = drive(sent->navigate().grant());
          continue;
        }
        const std::vector<int> free = FreeTargets(*admin, targets);
        const int target = free[rng() % free.size()];
        if (target == here) continue;
        v1::ReservePathReply reply;
        grpc::Status s = car.ReserveTarget(target, wait, &reply, wait ? 300ms : 10000ms);
        {
          std::lock_guard lock(mu);
          if (s.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED) {
            ++result.timeouts;  // e.g. a deadlock between waiting cars; the wait is withdrawn
            continue;
          }
          if (!s.ok()) {
            // A conflict (fail-fast) or no way around standing cars is a
            // fair answer; anything else is not.
            if (s.error_code() != grpc::StatusCode::FAILED_PRECONDITION) {
              result.violations.push_back(car.car_id() + ": " + s.error_message());
            }
            continue;
          }
        }
        here = drive(reply.grant());
      }
    });
  }
  go = true;
  for (auto& t : threads) t.join();
  for (auto& car : cars) car->Finish();
  return result;
}

class RaceTest : public RpcTest {};

TEST_F(RaceTest, EightCarsOnSeed16NeverShareAVertex) {
  // seed-16 has 12 role vertices: 8 cars leave 4 free targets, so every path
  // crosses the same four intersections and most requests conflict.
  StartServer();
  const RaceResult r = Race(channel_, {1, 2, 3, 4, 5, 8, 9, 12},
                            {1, 2, 3, 4, 5, 8, 9, 12, 13, 14, 15, 16}, 30, 8);
  for (const std::string& v : r.violations) ADD_FAILURE() << v;
  EXPECT_GE(r.grants, 8) << "timeouts: " << r.timeouts;
}

TEST_F(RaceTest, SixteenCarsOnAThousandVertexLotNeverShareAVertex) {
  const std::string lot_file = BundledLot("gen-1000");
  auto lot = LoadLotFile(lot_file);
  ASSERT_TRUE(lot.ok()) << lot.status().ToString();
  const std::vector<VertexId> parking = lot->WithRole(Role::kParking);
  ASSERT_GE(parking.size(), 40u);
  // 16 cars on the first parking spots, racing for 24 nearby ones: paths
  // overlap on the lanes between them.
  std::vector<int> starts(parking.begin(), parking.begin() + 16);
  std::vector<int> targets(parking.begin() + 16, parking.begin() + 40);
  targets.insert(targets.end(), starts.begin(), starts.end());
  StartServer(lot_file);
  const RaceResult r = Race(channel_, starts, targets, 20, 16);
  for (const std::string& v : r.violations) ADD_FAILURE() << v;
  EXPECT_GE(r.grants, 16) << "timeouts: " << r.timeouts;
}

// Whole-path grants (rules.h R2 and R4): pipelined, car-b and car-c would be
// granted behind car-a at once (ledger_stress_test checks that no waiter is
// overtaken under either rule set).
TEST_F(RaceTest, ConflictingWaitersAreGrantedFifoAndOthersAreNotHeldUp) {
  StartServer(LotWithPipelining("seed-16", false));
  auto a = Car("car-a", 1);
  auto b = Car("car-b", 2);
  auto c = Car("car-c", 8);
  auto d = Car("car-d", 12);
  v1::ReservePathReply ra;
  ASSERT_TRUE(a->ReservePath({1, 6, 10, 14}, false, &ra).ok());
  // car-b, then car-c, wait for 6; car-c's path also needs car-b's 7.
  auto wb = std::async(std::launch::async, [&] {
    v1::ReservePathReply r;
    grpc::Status s = b->ReservePath({2, 6, 7, 3}, true, &r, 30s);
    return std::make_pair(s, r);
  });
  ASSERT_TRUE(Eventually([&] { return Cars()["car-b"].state() == v1::CAR_WAITING; }));
  auto wc = std::async(std::launch::async, [&] {
    v1::ReservePathReply r;
    grpc::Status s = c->ReservePath({8, 7, 6, 5}, true, &r, 30s);
    return std::make_pair(s, r);
  });
  ASSERT_TRUE(Eventually([&] { return Cars()["car-c"].state() == v1::CAR_WAITING; }));
  // A request that shares nothing with them is granted at once, fail-fast.
  v1::ReservePathReply rd;
  ASSERT_TRUE(d->ReservePath({12, 11, 15}, false, &rd).ok());
  // car-a moves past 6: the earlier waiter (car-b) goes first.
  ASSERT_TRUE(a->Arrive(6).ok());
  ASSERT_TRUE(a->Release(1).ok());
  ASSERT_TRUE(a->Arrive(10).ok());
  ASSERT_TRUE(a->Release(6).ok());
  auto [sb, rb] = wb.get();
  ASSERT_TRUE(sb.ok()) << sb.error_message();
  EXPECT_EQ(Cars()["car-c"].state(), v1::CAR_WAITING) << "car-c overtook or was dropped";
  ASSERT_TRUE(b->Drive(rb.grant()).ok());  // car-b reaches 3 and frees 6 and 7
  auto [sc, rc] = wc.get();
  ASSERT_TRUE(sc.ok()) << sc.error_message();
  EXPECT_GT(rc.grant().grant_id(), rb.grant().grant_id());
  EXPECT_GT(rc.request_id(), rb.request_id());
}

}  // namespace
}  // namespace valet::testing
