#include "bench/ledger/ledger_bench.h"

#include <algorithm>
#include <fstream>
#include <iostream>
#include <map>
#include <stdexcept>
#include <memory>
#include <set>

#include "bench/ledger/bench_routes.h"
#include "bench/ledger/grpc_cycles.h"
#include "bench/ledger/inprocess_cycles.h"
#include "bench/ledger/pg_floor.h"
#include "bench/ledger/sqlite_floor.h"
#include "bench/support/bundled_lots.h"
#include "bench/support/scratch_dir.h"
#include "bench/support/table.h"
#include "server/lot/lot_writer.h"
#include "server/store/pg_conn.h"

namespace valet::bench {
namespace {

using Seconds_d = std::chrono::duration<double>;

std::vector<int> LengthsFor(const Lot& lot, const LedgerBenchOptions& o) {
  if (!o.lengths.empty()) return o.lengths;
  // seed-16's longest path is 5 vertices (leaf, three intersections, leaf).
  if (lot.vertices().size() < 50) return {2, 4};
  return {2, 10, 50};
}

std::string Ms(double ms) { return Fixed(ms, ms < 10 ? 2 : 1); }

std::string CarsCell(int asked, int got) {
  return got == asked ? std::to_string(got) : std::to_string(got) + " (of " + std::to_string(asked) + ")";
}

std::string ErrorsCell(const CycleResult& r) {
  return r.errors == 0 ? "0" : std::to_string(r.errors) + ": " + r.first_error.substr(0, 60);
}

class Bench {
 public:
  Bench(const LedgerBenchOptions& o, std::ostream& out)
      : o_(o), out_(out), dir_(o.dir), pg_(o.pg_uri.empty() ? nullptr : new PgScratch(o.pg_uri)) {}

  int Run() {
    const auto has = [&](const std::string& s) {
      return std::find(o_.sections.begin(), o_.sections.end(), s) != o_.sections.end();
    };
    Floor("before");
    if (has("inprocess")) InProcess();
    if (has("group")) Group();
    if (has("grpc")) Grpc();
    Floor("after");
    PrintFloor();
    if (!inprocess_.empty()) {
      out_ << "\n### In-process ledger (no gRPC), give-back = StopAt(path[0]), group commit on (max_group=64)\n\n";
      inprocess_.PrintMarkdown(out_);
    }
    if (!group_.empty()) {
      out_ << "\n### Group commit: max_group=1 vs 64, same cells back to back\n\n";
      group_.PrintMarkdown(out_);
    }
    if (!grpc_.empty()) {
      out_ << "\n### Through valet-server (gRPC) vs in process, same ops (ReservePath + ReleaseVertex per reserved vertex)\n\n";
      grpc_.PrintMarkdown(out_);
    }
    for (const std::string& n : notes_) out_ << "\nnote: " << n;
    out_ << "\n";
    return failed_ ? 1 : 0;
  }

 private:
  const Lot& GetLot(const std::string& name) {
    auto it = lots_.find(name);
    if (it == lots_.end()) it = lots_.emplace(name, LoadLot(name)).first;
    return it->second;
  }

  void Floor(const std::string& when) {
    std::cerr << "[ledger] floor (" << when << "): BEGIN IMMEDIATE; INSERT; COMMIT for " << o_.seconds << " s\n";
    floors_.emplace_back(when, MeasureSqliteFloor(dir_.Fresh("floor"), Seconds_d(o_.seconds)));
    if (pg_) {
      std::cerr << "[ledger] postgresql floor (" << when << "): BEGIN; INSERT; COMMIT for " << o_.seconds << " s\n";
      pg_floors_.emplace_back(when, MeasurePgFloor(pg_->Fresh(), Seconds_d(o_.seconds)));
    }
  }

  // Where a cell's ledger lives: a fresh SQLite file, or a fresh PostgreSQL database.
  std::string FreshDb(const std::string& stem) { return pg_ ? pg_->Fresh() : dir_.Fresh(stem); }

  // The ×floor divisor: PostgreSQL's floor when the cells run there.
  double FloorRate() const {
    const auto& floors = pg_ ? pg_floors_ : floors_;
    double sum = 0;
    for (const auto& [w, f] : floors) sum += f.commits_per_s;
    return floors.empty() ? 0 : sum / static_cast<double>(floors.size());
  }

  std::string XFloor(double ops_per_s) const { return Fixed(ops_per_s / FloorRate(), 2); }

  void PrintFloor() {
    out_ << "### SQLite floor (WAL, synchronous=FULL, one connection) in " << dir_.path().parent_path().string()
         << "\n\n";
    Table t({"when", "commits/s", "p50 ms", "p99 ms", "max ms"});
    double sqlite_sum = 0;
    for (const auto& [w, f] : floors_) {
      t.Add({w, Int(f.commits_per_s), Ms(f.commit.p50_ms), Ms(f.commit.p99_ms), Ms(f.commit.max_ms)});
      sqlite_sum += f.commits_per_s;
    }
    t.Add({pg_ ? "mean" : "mean (the ×floor divisor)",
           Int(floors_.empty() ? 0 : sqlite_sum / static_cast<double>(floors_.size())), "", "", ""});
    t.PrintMarkdown(out_);
    if (!pg_) return;
    out_ << "\n### PostgreSQL floor (synchronous_commit=on, one connection, BEGIN; INSERT; COMMIT) on "
         << pg::Redact(o_.pg_uri) << "; every cell below runs on this server\n\n";
    Table p({"when", "commits/s", "p50 ms", "p99 ms", "max ms"});
    for (const auto& [w, f] : pg_floors_) {
      p.Add({w, Int(f.commits_per_s), Ms(f.commit.p50_ms), Ms(f.commit.p99_ms), Ms(f.commit.max_ms)});
    }
    p.Add({"mean (the ×floor divisor)", Int(FloorRate()), "", "", ""});
    p.PrintMarkdown(out_);
  }

  // Routes for a cell, or empty with a note when the lot cannot take them.
  std::vector<CarRoute> Routes(const std::string& lot_name, int cars, int length, Contention c) {
    auto routes = PickRoutes(GetLot(lot_name), cars, length, c);
    if (routes.empty()) {
      Note(lot_name + ": no " + ContentionName(c) + " route of about " + std::to_string(length) +
           " vertices; cell skipped");
    }
    return routes;
  }

  // The lot `name` with whole-path grants (policy.pipelining off), under a
  // name of its own, and written out as a lot file for valet-server: the
  // name, and the file in lot_files_.
  std::string WholePathLot(const std::string& name) {
    const std::string key = name + " (whole-path grants)";
    if (lots_.count(key) > 0) return key;
    const Lot& lot = GetLot(name);
    Policy policy = lot.policy();
    policy.pipelining = false;
    auto whole = Lot::Build(lot.name(), lot.vertices(), policy);
    if (!whole.ok()) throw std::runtime_error(whole.status().ToString());
    const std::string stem = dir_.Fresh("whole-path-lot");
    const std::string graph = stem + ".graph";
    std::ofstream(graph) << FormatGraph(*whole);
    std::ofstream(stem + ".toml") << FormatLotToml(*whole, graph);
    lot_files_[key] = stem + ".toml";
    lots_.emplace(key, std::move(whole).value());
    return key;
  }

  void Note(const std::string& n) {
    if (std::find(notes_.begin(), notes_.end(), n) == notes_.end()) notes_.push_back(n);
  }

  CycleResult RunInProcess(const std::string& lot_name, const std::vector<CarRoute>& routes,
                            std::size_t max_group, GiveBack give_back) {
    InProcessCell cell{routes, max_group, give_back, Seconds_d(o_.seconds), FreshDb("ledger")};
    CycleResult r = RunInProcessCycles(GetLot(lot_name), cell);
    if (r.errors > 0) failed_ = true;
    return r;
  }

  void InProcess() {
    for (const std::string& lot_name : o_.lots) {
      const Lot& lot = GetLot(lot_name);
      for (int length : LengthsFor(lot, o_)) {
        for (Contention c : {Contention::kDisjoint, Contention::kShared}) {
          int last_got = -1;
          for (int cars : o_.cars) {
            auto routes = Routes(lot_name, cars, length, c);
            if (routes.empty()) break;
            const int got = static_cast<int>(routes.size());
            if (got == last_got) {
              Note(lot_name + " " + ContentionName(c) + " L=" + std::to_string(length) + ": " +
                   std::to_string(got) + " cars at most (homes must stay off other cars' paths); " +
                   "larger counts not run");
              break;
            }
            last_got = got;
            std::cerr << "[ledger] in-process " << lot_name << " " << ContentionName(c) << " L=" << length
                      << " cars=" << got << "\n";
            CycleResult r = RunInProcess(lot_name, routes, 64, GiveBack::kStopAt);
            inprocess_.Add({lot_name, ContentionName(c), std::to_string(length) + "→" + Fixed(r.path_length, 1),
                            CarsCell(cars, got), Int(r.ops_per_s()), XFloor(r.ops_per_s()),
                            Int(r.cycles_per_s()), Ms(r.grant.p50_ms), Ms(r.grant.p99_ms),
                            Ms(r.grant.max_ms), Fixed(static_cast<double>(r.ops) / std::max<double>(1, static_cast<double>(r.commits)), 2),
                            ErrorsCell(r)});
          }
        }
      }
    }
  }

  void Group() {
    const std::string& lot_name = o_.group_lot;
    for (Contention c : {Contention::kDisjoint, Contention::kShared}) {
      int last_got = -1;
      for (int cars : o_.cars) {
        auto routes = Routes(lot_name, cars, o_.group_length, c);
        if (routes.empty() || static_cast<int>(routes.size()) == last_got) break;
        last_got = static_cast<int>(routes.size());
        std::cerr << "[ledger] group commit " << lot_name << " " << ContentionName(c) << " cars=" << routes.size()
                  << ": max_group=1 then 64\n";
        CycleResult off = RunInProcess(lot_name, routes, 1, GiveBack::kStopAt);
        CycleResult on = RunInProcess(lot_name, routes, 64, GiveBack::kStopAt);
        const auto per_commit = [](const CycleResult& r) {
          return Fixed(static_cast<double>(r.ops) / std::max<double>(1, static_cast<double>(r.commits)), 2);
        };
        group_.Add({lot_name, ContentionName(c), Fixed(on.path_length, 1), CarsCell(cars, last_got),
                    Int(off.ops_per_s()), XFloor(off.ops_per_s()), Int(on.ops_per_s()), XFloor(on.ops_per_s()),
                    Fixed(on.ops_per_s() / std::max(1e-9, off.ops_per_s()), 2), per_commit(off), per_commit(on),
                    Ms(off.grant.p99_ms), Ms(on.grant.p99_ms), ErrorsCell(off) + "/" + ErrorsCell(on)});
      }
    }
  }

  void Grpc() {
    if (o_.server_binary.empty()) {
      Note("gRPC cells skipped: no valet-server binary");
      return;
    }
    // These clients give every vertex of a grant back as if all were held.
    // With pipelined grants (rules.h F1-F5) a shared car's grant may claim
    // hub vertices another car still holds, and a claim is not the car's to
    // release; so both sides of these cells run the lot with whole-path
    // grants. Disjoint grants never claim anything either way.
    const std::string& lot_name = o_.grpc_lot;
    const std::string whole = WholePathLot(lot_name);
    for (Contention c : {Contention::kDisjoint, Contention::kShared}) {
      int last_got = -1;
      for (int clients : o_.grpc_clients) {
        auto routes = Routes(whole, clients, o_.grpc_length, c);
        if (routes.empty() || static_cast<int>(routes.size()) == last_got) break;
        last_got = static_cast<int>(routes.size());
        std::cerr << "[ledger] gRPC " << lot_name << " " << ContentionName(c) << " clients=" << routes.size() << "\n";
        GrpcCell cell{o_.server_binary, lot_files_.at(whole), routes, Seconds_d(o_.seconds),
                      FreshDb("server"), dir_.path().string() + "/server.log"};
        CycleResult g = RunGrpcCycles(cell);
        if (g.errors > 0) failed_ = true;
        CycleResult in = RunInProcess(whole, routes, 64, GiveBack::kReleaseEach);
        grpc_.Add({lot_name, ContentionName(c), Fixed(g.path_length, 1), CarsCell(clients, last_got),
                   Int(g.ops_per_s()), XFloor(g.ops_per_s()), Int(in.ops_per_s()), XFloor(in.ops_per_s()),
                   Fixed(g.ops_per_s() / std::max(1e-9, in.ops_per_s()), 2), Ms(g.grant.p50_ms),
                   Ms(g.grant.p99_ms), Ms(g.grant.max_ms), Ms(in.grant.p50_ms), Ms(in.grant.p99_ms),
                   ErrorsCell(g) + "/" + ErrorsCell(in)});
      }
    }
  }

  const LedgerBenchOptions& o_;
  std::ostream& out_;
  ScratchDir dir_;
  std::unique_ptr<PgScratch> pg_;  // set with --db postgresql://…
  std::map<std::string, Lot> lots_;
  std::map<std::string, std::string> lot_files_;  // of the lots WholePathLot wrote
  std::vector<std::pair<std::string, FloorResult>> floors_;
  std::vector<std::pair<std::string, FloorResult>> pg_floors_;
  Table inprocess_{{"lot", "contention", "path asked→got", "cars", "ops/s", "×floor", "cycles/s",
                    "grant p50 ms", "p99 ms", "max ms", "ops/commit", "errors"}};
  Table group_{{"lot", "contention", "path", "cars", "ops/s g=1", "×floor", "ops/s g=64", "×floor",
                "g64/g1", "ops/commit g=1", "ops/commit g=64", "grant p99 g=1", "grant p99 g=64", "errors"}};
  Table grpc_{{"lot", "contention", "path", "clients", "gRPC ops/s", "×floor", "in-proc ops/s", "×floor",
               "gRPC/in-proc", "gRPC grant p50 ms", "p99", "max", "in-proc grant p50", "p99", "errors"}};
  std::vector<std::string> notes_;
  bool failed_ = false;
};

}  // namespace

int RunLedgerBench(const LedgerBenchOptions& options, std::ostream& out) {
  Bench bench(options, out);
  return bench.Run();
}

}  // namespace valet::bench
