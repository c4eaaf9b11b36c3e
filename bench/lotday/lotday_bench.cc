#include "bench/lotday/lotday_bench.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>
#include <stdexcept>

#include "bench/lotday/day_sim.h"
#include "bench/lotday/demand.h"
#include "bench/lotday/line_plot.h"
#include "bench/support/bundled_lots.h"
#include "bench/support/scratch_dir.h"
#include "bench/support/table.h"
#include "server/planner/planner.h"

namespace valet::bench {
namespace {

using lotday::DayResult;

// Nearest rank; 0 without samples.
double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size())));
  return v[std::clamp<std::size_t>(rank, 1, v.size()) - 1];
}

std::string Spread(const std::vector<double>& v) {
  if (v.empty()) return "-";
  return Fixed(Percentile(v, 0.5), 0) + " / " + Fixed(Percentile(v, 0.95), 0) + " / " +
         Fixed(Percentile(v, 1.0), 0);
}

// Hand-overs per hour where they came thickest: the most in any hour, or,
// when they all fall within an hour, their pace from the first to the last
// ((n - 1) intervals: a rate over the span from the first request would
// leave out the last user's dwell and overstate it).
double BusiestRate(const DayResult& r) {
  std::vector<double> at;
  for (const auto& p : r.pickups) at.push_back(p.requested_s + p.wait_s);
  if (at.size() < 2) return 0;
  std::sort(at.begin(), at.end());
  const double span = at.back() - at.front();
  if (span < 3600) return span > 0 ? static_cast<double>(at.size() - 1) * 3600.0 / span : 0;
  std::size_t best = 0;
  for (std::size_t i = 0, j = 0; j < at.size(); ++j) {
    while (at[j] - at[i] > 3600) ++i;
    best = std::max(best, j - i + 1);
  }
  return static_cast<double>(best);
}

// The bays' limit on hand-overs: every pick-up vertex busy back to back,
// each hand-over taking the mean dwell, the time to clear the vertex's
// radius and the approach from the parking spot nearest to it.
double BaysLimit(const Lot& lot, const lotday::SimParams& p) {
  const std::vector<VertexId> pickups = lot.WithRole(Role::kPickup);
  std::vector<VertexId> spots = lot.WithRole(Role::kParking);
  for (VertexId c : lot.WithRole(Role::kCharging)) spots.push_back(c);
  double per_cycle = 0;
  for (VertexId u : pickups) {
    double nearest = std::numeric_limits<double>::infinity();
    for (VertexId s : spots) {
      auto path = PlanPath(lot, s, u);
      if (path.ok()) nearest = std::min(nearest, PathLength(lot, *path) / p.speed);
    }
    per_cycle += (p.dwell_min_s + p.dwell_max_s) / 2 + lot.policy().vertex_radius / p.speed +
                 (std::isfinite(nearest) ? nearest : 0);
  }
  per_cycle /= static_cast<double>(std::max<std::size_t>(1, pickups.size()));
  return static_cast<double>(pickups.size()) * 3600.0 / per_cycle;
}

}  // namespace

int RunLotdayBench(const LotdayOptions& o, std::ostream& out) {
  ScratchDir scratch(o.dir);
  Table table({"lot", "scenario", "cars", "policy", "drop-off wait s p50/p95/max", "entrance queue max",
               "pick-up wait s p50/p95/max",
               "wait/drive p50/p95", "pick-ups", "missions/h", "chargers busy %", "charged at pick-up %", "asked while charging",
               "deadlocks", "stalls", "make_room", "hand-overs/h", "bays' limit/h", "unserved", "wall s"});
  std::vector<lotday::LineChart> charts;
  int status = 0;
  for (const std::string& lot_name : o.lots) {
    const Lot lot = LoadLot(lot_name);
    for (int cars : o.cars) {
      for (const std::string& scenario : o.scenarios) {
        lotday::DemandParams dp;
        if (scenario == "day") {
          dp.scenario = lotday::Scenario::kDay;
        } else if (scenario == "rush") {
          dp.scenario = lotday::Scenario::kRush;
        } else {
          throw std::runtime_error("unknown scenario '" + scenario + "' (day, rush)");
        }
        dp.cars = cars;
        const int spots = static_cast<int>(lot.WithRole(Role::kParking).size());
        if (dp.scenario == lotday::Scenario::kRush && cars > spots) {
          std::cerr << "[lotday] " << lot_name << " rush: " << spots << " parking spots, so " << spots
                    << " cars, not " << cars << "\n";
          dp.cars = spots;
        }
        dp.hours = o.hours;
        dp.seed = o.seed;
        dp.any_share = o.any_share;
        dp.rush_per_hour = o.rush_per_hour;
        const lotday::Demand demand = lotday::MakeDemand(dp);
        const bool day = dp.scenario == lotday::Scenario::kDay;
        lotday::LineChart chart;
        chart.title = lot_name + ", " + scenario + ", " + std::to_string(dp.cars) + " cars: pick-up wait";
        chart.x_label = day ? "time of the request (hour of the day)" : "time of the request (minutes into the rush)";
        chart.y_label = "wait until hand-over (s)";
        for (const std::string& policy_name : o.policies) {
          lotday::SimParams sp;
          if (policy_name == "baseline") {
            sp.policy = PickupPolicy::kBaseline;
          } else if (policy_name == "nearest") {
            sp.policy = PickupPolicy::kNearest;
          } else {
            throw std::runtime_error("unknown policy '" + policy_name + "' (baseline, nearest)");
          }
          sp.speed = o.speed > 0 ? o.speed : lot.policy().max_wheel_speed;
          sp.charge_per_hour = o.charge_per_hour;
          sp.seed = o.seed;
          std::cerr << "[lotday] " << lot_name << " " << scenario << " cars=" << dp.cars << " " << policy_name
                    << " ..." << std::flush;
          DayResult r;
          try {
            lotday::DaySim sim(lot, demand, sp, scratch.Fresh("lotday"));
            r = sim.Run();
          } catch (const std::exception& e) {
            std::cerr << " failed: " << e.what() << "\n";
            status = 1;
            continue;
          }
          const int unserved = r.pickups_requested - static_cast<int>(r.pickups.size());
          std::cerr << " " << r.pickups.size() << "/" << r.pickups_requested << " handed over, "
                    << Fixed(r.end_s / 3600.0, 2) << " h simulated, " << Fixed(r.wall_s, 1) << " s wall\n";
          if (r.errors > 0) {
            std::cerr << "[lotday]   " << r.errors << " model errors; the first: " << r.first_error << "\n";
            status = 1;
          }
          if (unserved > 0 || r.cars_left_in_lot > 0) {
            std::cerr << "[lotday]   not drained: " << unserved << " pick-ups unserved, " << r.cars_left_in_lot
                      << " cars still in the lot\n";
            status = 1;
          }
          std::vector<double> waits, ratios;
          int charged = 0;
          int while_charging = 0;
          lotday::LineSeries series{policy_name, {}};
          for (const auto& p : r.pickups) {
            waits.push_back(p.wait_s);
            if (p.unloaded_s > 0) ratios.push_back(p.wait_s / p.unloaded_s);
            if (p.battery >= lot.policy().battery_charged) ++charged;
            if (p.was_charging) ++while_charging;
            series.points.emplace_back(day ? dp.day_start_h + p.requested_s / 3600.0 : p.requested_s / 60.0, p.wait_s);
          }
          chart.series.push_back(std::move(series));
          const double hours = std::max(r.end_s, 1.0) / 3600.0;
          table.Add({lot_name, scenario, std::to_string(dp.cars), policy_name, Spread(r.dropoff_waits_s),
                     demand.arrivals.empty() ? "-" : Int(r.entrance_queue_max), Spread(waits),
                     ratios.empty() ? "-" : Fixed(Percentile(ratios, 0.5), 1) + " / " + Fixed(Percentile(ratios, 0.95), 1),
                     Int(static_cast<double>(r.pickups.size())), Fixed(static_cast<double>(r.missions_done) / hours, 0),
                     r.chargers > 0 ? Fixed(100.0 * r.charging_s / (r.chargers * std::max(r.end_s, 1.0)), 0) : "-",
                     r.pickups.empty() ? "-" : Fixed(100.0 * charged / static_cast<double>(r.pickups.size()), 0),
                     Int(while_charging),
                     Int(static_cast<double>(r.deadlocks)), Int(static_cast<double>(r.stalls)),
                     Int(static_cast<double>(r.make_room)), Fixed(BusiestRate(r), 0), Fixed(BaysLimit(lot, sp), 0),
                     Int(unserved), Fixed(r.wall_s, 1)});
        }
        charts.push_back(std::move(chart));
      }
    }
  }
  table.PrintMarkdown(out);
  if (!o.svg.empty()) {
    lotday::WriteLineSvg(o.svg, charts);
    std::cerr << "[lotday] plot written to " << o.svg << "\n";
  }
  return status;
}

}  // namespace valet::bench
