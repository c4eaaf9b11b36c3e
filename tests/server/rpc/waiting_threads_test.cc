// A thousand waiting reservations must not cost the server a thousand
// threads (issue 15): the server's thread count, read from /proc/<pid>/task,
// may grow by no more than a small constant between "1,001 Drive sessions
// open" and "1,000 ReservePath(wait) queued".
//
// The lot is a star written for the test: hub 1, held by a standing car
// (car 0, no grant through it, so never followed: rules.h F1), and for each
// of 1,000 cars a spoke a_i – 1 – b_i. Every car asks for [a_i, 1, b_i] and
// waits behind car 0. Car 0 then reserves [1, spare]: now it drives a grant
// through the hub, the hub is followed, and every waiter is granted with a
// claim on it behind car 0 (F1, F2). So the unblocking is real: every one
// of the 1,001 calls must be granted within kUnblockBound (20 s, a bound on
// a frozen lot, not a speed target: 2.2 s here on a loaded machine).
//
// Before issue 15 this failed twice over. On the synchronous gRPC server
// each waiting ReservePath held a thread (threads grew from 2,019 to
// 3,020). And none was granted within 20 s: the ledger's promotion rebuilt
// its WaitGraph after every grant, with edges from each waiter to every
// earlier waiter on the hub, so freeing the hub cost n^3 (with 50, 200, 400
// waiters: 46 ms, 0.67 s, 3.3 s). The wait graph now keeps one edge per
// vertex to the nearest earlier waiter, and the claim queues are an index.
#include <gtest/gtest.h>
#include <grpcpp/grpcpp.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numbers>
#include <string>
#include <vector>

#include "server/lot/lot.h"
#include "server/lot/lot_writer.h"
#include "support/swarm.h"
#include "tests/server/rpc/server_process.h"
#include "tests/support/temp_dir.h"
#include "valet/v1/admin.grpc.pb.h"

namespace valet::testing {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

// VALET_WAITING_THREADS_CARS: fewer waiters, to see the unblocking work
// where the ledger's promotion is quick (default the 1,000).
int Waiters() {
  const char* text = std::getenv("VALET_WAITING_THREADS_CARS");
  return text == nullptr || *text == '\0' ? 1000 : std::atoi(text);
}
const int kWaiters = Waiters();
constexpr int kThreadSlack = 32;  // the "flat": gRPC's own pollers and executors may vary
// How long the grants may take to arrive once the hub is free, before the
// rest are cancelled: bounds the test's run time whatever the server.
constexpr std::chrono::milliseconds kUnblockBound{20'000};
constexpr VertexId kHub = 1;
constexpr VertexId kSpare = 2;  // where the standing car goes when it leaves
VertexId SpokeStart(int i) { return 3 + 2 * i; }
VertexId SpokeEnd(int i) { return 4 + 2 * i; }

// The star lot of the file comment, as the two files the server loads.
std::string WriteStarLot(const TempDir& dir) {
  std::vector<Vertex> vertices;
  Vertex hub{kHub, {50, 50}, Role::kNone, {kSpare}};
  vertices.push_back(Vertex{kSpare, {50, 95}, Role::kParking, {kHub}});
  for (int i = 0; i < kWaiters; ++i) {
    const double angle = 2 * std::numbers::pi * i / kWaiters;
    hub.neighbours.push_back(SpokeStart(i));
    hub.neighbours.push_back(SpokeEnd(i));
    vertices.push_back(Vertex{SpokeStart(i),
                              {50 + 20 * std::cos(angle), 50 + 20 * std::sin(angle)},
                              Role::kNone,
                              {kHub}});
    vertices.push_back(Vertex{SpokeEnd(i),
                              {50 + 40 * std::cos(angle), 50 + 40 * std::sin(angle)},
                              Role::kParking,
                              {kHub}});
  }
  vertices.push_back(std::move(hub));
  Policy policy;
  policy.vertex_radius = 0.05;  // spoke starts are 0.125 apart on their circle
  // Nothing here drives: a loaded machine must not make a car lost.
  policy.heartbeat_timeout_s = 120;
  auto lot = Lot::Build("star-" + std::to_string(kWaiters), std::move(vertices), policy);
  EXPECT_TRUE(lot.ok()) << lot.status().ToString();
  if (!lot.ok()) return "";
  std::ofstream(dir.File("star.graph")) << FormatGraph(*lot);
  std::ofstream(dir.File("star.toml")) << FormatLotToml(*lot, "star.graph");
  return dir.File("star.toml");
}

int ThreadsOf(pid_t pid) {
  int n = 0;
  for ([[maybe_unused]] const auto& entry :
       std::filesystem::directory_iterator("/proc/" + std::to_string(pid) + "/task")) {
    ++n;
  }
  return n;
}

TEST(WaitingThreads, AThousandWaitingReservationsKeepTheThreadCountFlatAndAreAllGranted) {
  TempDir dir;
  const std::string lot = WriteStarLot(dir);
  ASSERT_FALSE(lot.empty());
  ServerProcess server({lot, dir.File("valet.db"), dir.File("server.log"), {}});
  ASSERT_TRUE(server.Start()) << server.why();
  auto admin = v1::Admin::NewStub(
      grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials()));

  support::DriveSwarm::Options options;
  options.address = server.address();
  options.cars = kWaiters + 1;
  options.prefix = "car-";
  options.vertices.push_back(kHub);  // car 0 stands on the hub
  for (int i = 0; i < kWaiters; ++i) options.vertices.push_back(SpokeStart(i));
  options.reserve_deadline = milliseconds(120'000);
  support::DriveSwarm swarm(options);
  ASSERT_TRUE(swarm.Start()) << swarm.why();
  auto& counts = swarm.counts();
  ASSERT_TRUE(swarm.Await(counts.welcomed, kWaiters + 1, milliseconds(120'000)))
      << counts.welcomed << " of " << kWaiters + 1 << " cars welcomed\n" << server.Log();

  const auto opened = std::chrono::steady_clock::now();
  const int threads_open = ThreadsOf(server.pid());
  for (int i = 0; i < kWaiters; ++i) {
    ASSERT_TRUE(swarm.Reserve(i + 1, {SpokeStart(i), kHub, SpokeEnd(i)})) << "car " << i + 1;
  }
  // Until the server has every one of them queued (its own count), or a
  // call ends early (then it did not wait: the test's premise is wrong).
  int waiting = 0;
  const auto until = std::chrono::steady_clock::now() + seconds(120);
  while (std::chrono::steady_clock::now() < until && counts.reserves_ended == 0) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + seconds(10));
    v1::GetStatsReply stats;
    const grpc::Status s = admin->GetStats(&context, v1::GetStatsRequest{}, &stats);
    ASSERT_TRUE(s.ok()) << s.error_message();
    waiting = stats.waiting_requests();
    if (waiting >= kWaiters) break;
    // Between two polls the requests keep arriving; an event wait on the
    // ledger is not exposed over gRPC, so this is a bounded poll.
    swarm.Await(counts.reserves_ended, 1, milliseconds(50));
  }
  ASSERT_EQ(counts.reserves_ended, 0) << "a ReservePath ended before the hub was freed";
  ASSERT_EQ(waiting, kWaiters) << "the server has " << waiting << " of " << kWaiters
                               << " requests waiting";
  const int threads_waiting = ThreadsOf(server.pid());
  std::cout << kWaiters << " requests waiting "
            << std::chrono::duration_cast<milliseconds>(std::chrono::steady_clock::now() - opened).count()
            << " ms after the first was sent" << std::endl;
  EXPECT_LE(threads_waiting - threads_open, kThreadSlack)
      << "server threads grew from " << threads_open << " to " << threads_waiting << " with "
      << kWaiters << " waiting reservations";

  // Car 0 leaves the hub: every waiter may be granted behind it, and must
  // be. What is still waiting at the bound is cancelled by the swarm's
  // destructor.
  const auto unblocked = std::chrono::steady_clock::now();
  ASSERT_TRUE(swarm.Reserve(0, {kHub, kSpare}));
  const bool all = swarm.Await(counts.reserves_ended, kWaiters + 1, kUnblockBound);
  const auto took = std::chrono::duration_cast<milliseconds>(std::chrono::steady_clock::now() - unblocked);
  std::cout << counts.granted << " of " << kWaiters + 1 << " ReservePath calls granted "
            << (all ? "all " : "") << "within " << took.count() << " ms of the hub's release; "
            << "server threads " << threads_open << " with the sessions open, " << threads_waiting
            << " with the reservations waiting" << std::endl;
  EXPECT_TRUE(all) << "only " << counts.reserves_ended << " of " << kWaiters + 1
                   << " ReservePath calls ended within " << kUnblockBound.count()
                   << " ms of the hub's release: the lot froze";
  std::lock_guard lock(counts.mu);
  for (const auto& [code, calls] : counts.reserve_codes) {
    EXPECT_EQ(code, 0) << calls << " ReservePath calls ended with status " << code;
  }
}

}  // namespace
}  // namespace valet::testing
