#include "bench/fleet/fleet_bench.h"

#include <cmath>
#include <iostream>
#include <limits>
#include <stdexcept>

#include "bench/fleet/fleet_sim.h"
#include "bench/fleet/paper_locking.h"
#include "bench/fleet/svg_plot.h"
#include "bench/fleet/valet_strategy.h"
#include "bench/support/bundled_lots.h"
#include "bench/support/scratch_dir.h"
#include "bench/support/table.h"

namespace valet::bench {
namespace {

StrategyFactory Factory(const std::string& name, const Lot& lot, int cars, ScratchDir& dir) {
  if (name == "valet" || name == "valet-pipelined") {
    const bool pipelined = name == "valet-pipelined";
    const std::string db = dir.Fresh(pipelined ? "fleet-valet-pipelined" : "fleet-valet");
    return [&lot, cars, db, pipelined](FleetWorld& w) {
      return MakeValetStrategy(lot, cars, w, db, pipelined);
    };
  }
  PaperLocking locking;
  if (name == "variant-4") locking = PaperLocking::Variant4();
  else if (name == "csharp") locking = PaperLocking::CSharp();
  else if (name == "semaphore") locking = PaperLocking::Semaphore();
  else if (name == "next-vertex") locking = PaperLocking::NextVertex();
  else throw std::runtime_error("unknown strategy '" + name +
                                "' (valet, valet-pipelined, variant-4, csharp, semaphore, next-vertex)");
  return [&lot, cars, locking](FleetWorld& w) { return MakePaperStrategy(locking, lot, cars, w); };
}

}  // namespace

int RunFleetBench(const FleetBenchOptions& o, std::ostream& out) {
  ScratchDir dir(o.dir);
  Table table({"lot", "cars", "strategy", "missions", "missions/h", "wait mean s", "wait max s",
               "deadlocks", "aborted", "makespan s", "lower bound s", "makespan/LB", "model wall s"});
  BarChart ratio{"makespan / no-interference lower bound (lower is better; 1 = every car as if alone)",
                 "makespan / lower bound", o.strategies, {}, 1.0};
  BarChart waits{"mean wait per mission for a grant or locks, simulated seconds", "wait s",
                 o.strategies, {}, 0};
  std::vector<std::string> notes;
  bool failed = false;
  for (const std::string& lot_name : o.lots) {
    const Lot lot = LoadLot(lot_name);
    const int capacity = FleetCapacity(lot);
    int last = -1;
    for (int asked : o.cars) {
      const int cars = std::min(asked, capacity);
      if (cars == last) continue;
      if (cars < asked) {
        notes.push_back(lot_name + ": " + std::to_string(asked) + " cars capped at " +
                        std::to_string(cars) + " (half its " + std::to_string(capacity * 2) +
                        " role vertices: each car needs a start and a target claimed)");
      }
      last = cars;
      BarGroup r{lot_name + ", " + std::to_string(cars) + " cars", {}};
      BarGroup w{r.label, {}};
      for (const std::string& name : o.strategies) {
        std::cerr << "[fleet] " << lot_name << " cars=" << cars << " " << name << "\n";
        FleetRun run;
        try {
          run = SimulateFleet(lot, cars, o.script, Factory(name, lot, cars, dir));
        } catch (const std::exception& e) {
          std::cerr << "[fleet] " << name << " failed: " << e.what() << "\n";
          notes.push_back(lot_name + " " + std::to_string(cars) + " cars " + name + ": " + e.what());
          failed = true;
          r.values.push_back(std::numeric_limits<double>::quiet_NaN());
          w.values.push_back(std::numeric_limits<double>::quiet_NaN());
          continue;
        }
        if (run.stalled) failed = true;
        const std::string deadlocks =
            std::to_string(run.deadlocks) +
            (run.ledger_deadlocks > 0 ? " (ledger reported " + std::to_string(run.ledger_deadlocks) + ")" : "");
        table.Add({lot_name, std::to_string(cars), name + (run.stalled ? " (STALLED)" : ""),
                   std::to_string(run.missions), Fixed(run.missions_per_hour(), 0), Fixed(run.wait_mean_s, 1),
                   Fixed(run.wait_max_s, 1), deadlocks, std::to_string(run.aborted), Fixed(run.makespan_s, 0),
                   Fixed(run.lower_bound_s, 0), Fixed(run.makespan_ratio(), 2), Fixed(run.wall_s, 2)});
        r.values.push_back(run.stalled ? std::numeric_limits<double>::quiet_NaN() : run.makespan_ratio());
        w.values.push_back(run.stalled ? std::numeric_limits<double>::quiet_NaN() : run.wait_mean_s);
      }
      ratio.groups.push_back(std::move(r));
      waits.groups.push_back(std::move(w));
    }
  }
  const ScriptParams& s = o.script;
  out << "### Fleet model: " << s.missions_per_car << " missions per car, seed " << s.seed << ", speed "
      << s.speed << " units/s, clearing " << s.clear_min_s << "-" << s.clear_max_s << " s, obstruction "
      << s.obstruction_per_step * 100 << "% per step for " << s.obstruction_min_s << "-" << s.obstruction_max_s
      << " s, dwell " << s.dwell_min_s << "-" << s.dwell_max_s << " s, tow " << s.tow_s << " s\n\n";
  table.PrintMarkdown(out);
  for (const std::string& n : notes) out << "\nnote: " << n;
  out << "\n";
  if (!o.svg.empty()) {
    WriteSvg(o.svg, {ratio, waits});
    std::cerr << "[fleet] plot written to " << o.svg << "\n";
  }
  return failed ? 1 : 0;
}

}  // namespace valet::bench
