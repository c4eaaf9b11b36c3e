// valet-bench-micro: Google Benchmark micro-benchmarks of the pieces a grant
// pays for besides the disk — planning a path on a large lot, the audit
// row's chain hash, and the ledger's decision (rules::Reserve) without a store.
#include <benchmark/benchmark.h>

#include <stdexcept>

#include "bench/support/bundled_lots.h"
#include "server/audit/audit_chain.h"
#include "server/ledger/ledger_state.h"
#include "server/ledger/rules.h"
#include "server/ledger/txn.h"
#include "server/lot/generator.h"
#include "server/planner/planner.h"

namespace valet::bench {
namespace {

// Opposite corners of the lot's role vertices: the longest trips.
std::pair<VertexId, VertexId> FarApart(const Lot& lot) {
  const auto spots = lot.WithRole(Role::kParking);
  if (spots.size() < 2) throw std::runtime_error(lot.name() + " has fewer than 2 parking spots");
  return {spots.front(), spots.back()};
}

void BM_PlanPath(benchmark::State& state) {
  const Lot lot = GenerateLot({static_cast<int>(state.range(0)), 1});
  const auto [from, to] = FarApart(lot);
  std::size_t length = 0;
  for (auto _ : state) {
    auto path = PlanPath(lot, from, to);
    if (!path.ok()) state.SkipWithError(path.status().ToString().c_str());
    length = path.ok() ? path->size() : 0;
    benchmark::DoNotOptimize(length);
  }
  state.counters["path_vertices"] = static_cast<double>(length);
}
BENCHMARK(BM_PlanPath)->Arg(200)->Arg(1000)->Arg(10000)->Unit(benchmark::kMicrosecond);

void BM_AuditChainHash(benchmark::State& state) {
  AuditRecord row;
  row.seq = 12345;
  row.at_ms = 1700000000000;
  row.kind = AuditKind::kGrant;
  row.car_id = "car-17";
  row.vertex_id = 42;
  row.grant_id = 99;
  row.request_id = 101;
  row.path = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  std::string prev = GenesisHash();
  for (auto _ : state) {
    prev = ChainHash(prev, row);
    benchmark::DoNotOptimize(prev);
  }
}
BENCHMARK(BM_AuditChainHash);

// The decision alone: Reserve then StopAt on in-memory state, as the writer
// thread runs them, with no SQLite. What the floor ratio leaves for the disk.
void BM_RulesReserveStop(benchmark::State& state) {
  const Lot lot = LoadLot("gen-1000");
  const auto [from, to] = FarApart(lot);
  auto path = PlanPath(lot, from, to);
  if (!path.ok()) throw std::runtime_error(path.status().ToString());
  LedgerState s;
  rules::Granted granted;
  Epoch epoch = 0;
  {
    Txn txn(s, 0);
    auto session = rules::Attach(lot, txn, "car-1", from, std::nullopt, granted);
    if (!session.ok()) throw std::runtime_error(session.status().ToString());
    epoch = session->epoch;
  }
  for (auto _ : state) {
    Txn txn(s, 0);
    auto out = rules::Reserve(lot, txn, {"car-1", epoch, *path, true}, granted);
    Status stop = rules::StopAt(lot, txn, "car-1", epoch, from, "bench", granted);
    if (!out.ok() || !stop.ok()) state.SkipWithError("reserve/stop failed");
    benchmark::DoNotOptimize(txn.change());
  }
  state.counters["path_vertices"] = static_cast<double>(path->size());
}
BENCHMARK(BM_RulesReserveStop)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace valet::bench

BENCHMARK_MAIN();
