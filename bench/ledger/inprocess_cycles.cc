#include "bench/ledger/inprocess_cycles.h"

#include <atomic>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "server/ledger/grant_board.h"
#include "server/ledger/ledger.h"
#include "server/store/open_store.h"
#include "server/store/sqlite_store.h"

namespace valet::bench {

std::string GiveBackName(GiveBack g) { return g == GiveBack::kStopAt ? "stop-at" : "release-each"; }

namespace {

struct CarTally {
  LatencySamples grant;
  LatencySamples op;
  std::uint64_t cycles = 0;
  std::uint64_t ops = 0;
  std::uint64_t errors = 0;
  std::string first_error;

  void Error(const std::string& what) {
    if (errors++ == 0) first_error = what;
  }
};

// A call to the ledger, timed.
template <typename F>
auto Timed(CarTally& tally, F&& call) {
  const auto t0 = Clock::now();
  auto out = call();
  tally.op.Add(Clock::now() - t0);
  ++tally.ops;
  return out;
}

void DriveCar(Ledger& ledger, GrantBoard& board, const std::string& car, Epoch epoch,
              const CarRoute& route, GiveBack give_back, bool wait, Clock::time_point until,
              CarTally& tally) {
  while (Clock::now() < until) {
    const auto asked = Clock::now();
    auto out = Timed(tally, [&] { return ledger.Reserve({car, epoch, route.path, wait}); });
    if (!out.ok()) {
      tally.Error("reserve: " + out.status().ToString());
      continue;
    }
    if (out->kind == ReserveOutcome::Kind::kDenied) {
      tally.Error("reserve denied without waiting");
      continue;
    }
    if (out->kind == ReserveOutcome::Kind::kWaiting &&
        !board.Wait(out->request_id, Clock::now() + std::chrono::seconds(60))) {
      tally.Error("a waiting request was not granted within 60 s");
      return;
    }
    tally.grant.Add(Clock::now() - asked);
    if (give_back == GiveBack::kStopAt) {
      Status s = Timed(tally, [&] { return ledger.StopAt(car, epoch, route.path.front(), "bench"); });
      if (!s.ok()) tally.Error("stop: " + s.ToString());
    } else {
      for (std::size_t i = route.path.size(); i-- > 1;) {
        Status s = Timed(tally, [&] { return ledger.Release(car, epoch, route.path[i]); });
        if (!s.ok()) tally.Error("release: " + s.ToString());
      }
    }
    ++tally.cycles;
  }
}

}  // namespace

CycleResult RunInProcessCycles(const Lot& lot, const InProcessCell& cell) {
  auto store = [&]() -> Result<std::unique_ptr<Store>> {
    if (IsPostgresSpec(cell.db_path)) return OpenStore(cell.db_path);  // synchronous_commit on
    SqliteOptions sqlite;
    sqlite.synchronous = SqliteOptions::Sync::kFull;  // what valet-server uses, and the floor
    auto opened = SqliteStore::Open(cell.db_path, sqlite);
    if (!opened.ok()) return opened.status();
    return std::unique_ptr<Store>(std::move(opened).value());
  }();
  if (!store.ok()) throw std::runtime_error(store.status().ToString());
  GrantBoard board;
  LedgerOptions options;
  options.max_group = cell.max_group;
  options.listener.on_granted = [&board](RequestId id, const Grant& g) { board.Post(id, g); };
  auto opened = Ledger::Open(lot, std::move(store).value(), std::move(options));
  if (!opened.ok()) throw std::runtime_error(opened.status().ToString());
  Ledger& ledger = **opened;

  std::vector<Epoch> epochs;
  for (std::size_t i = 0; i < cell.routes.size(); ++i) {
    auto session = ledger.Attach("car-" + std::to_string(i + 1), cell.routes[i].home);
    if (!session.ok()) throw std::runtime_error("attach: " + session.status().ToString());
    epochs.push_back(session->epoch);
  }
  const LedgerStats before = ledger.Stats();
  // Only shared routes ever conflict; waiting there is what is measured.
  const bool wait = true;
  std::vector<CarTally> tallies(cell.routes.size());
  const auto start = Clock::now();
  const auto until = start + std::chrono::duration_cast<Clock::duration>(cell.run_for);
  {
    std::vector<std::jthread> cars;
    for (std::size_t i = 0; i < cell.routes.size(); ++i) {
      cars.emplace_back([&, i] {
        DriveCar(ledger, board, "car-" + std::to_string(i + 1), epochs[i], cell.routes[i],
                 cell.give_back, wait, until, tallies[i]);
      });
    }
  }
  CycleResult r;
  r.seconds = Seconds(Clock::now() - start);
  const LedgerStats after = ledger.Stats();
  r.commits = after.commits - before.commits;
  r.cars = static_cast<int>(cell.routes.size());
  r.path_length = MeanLength(cell.routes);
  LatencySamples grant, op;
  for (CarTally& t : tallies) {
    r.cycles += t.cycles;
    r.ops += t.ops;
    if (t.errors > 0 && r.errors == 0) r.first_error = t.first_error;
    r.errors += t.errors;
    grant.Merge(t.grant);
    op.Merge(t.op);
  }
  r.grant = grant.Summarize();
  r.op = op.Summarize();
  return r;
}

}  // namespace valet::bench
