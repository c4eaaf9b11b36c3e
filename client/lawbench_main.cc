// valet-car-lawbench: measures the control laws on the simulator's physics
// over a fixed set of runs (routes of seed-16 × starting headings every 30°)
// and prints the Markdown table of client/README.md.
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "client/law_trial.h"

int main() {
  using namespace valet::car;
  const LotMap lot = Seed16Map();
  // From the drop-off to parking, across the lot, and a leaf-to-leaf route
  // with two intersections and a right angle at each.
  const std::vector<std::vector<VertexId>> routes = {
      {1, 6, 5}, {1, 6, 10, 14}, {2, 6, 7, 3}, {13, 10, 11, 12}, {9, 10, 11, 15}};
  std::printf("| law | runs | reached | time to target, mean (s) | max (s) | cross-track mean | "
              "cross-track max | final error mean | driven in reverse | off-path ticks |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  for (const char* name : {"paper", "heading"}) {
    auto law = MakeControlLaw(name, 10, lot.policy.max_wheel_speed);
    if (!law.ok()) {
      std::fprintf(stderr, "%s\n", law.status().ToString().c_str());
      return 1;
    }
    int runs = 0, reached = 0, off_path = 0;
    double time_sum = 0, time_max = 0, cross_sum = 0, cross_max = 0, final_sum = 0, reverse_sum = 0;
    for (const auto& route : routes) {
      for (int k = 0; k < 12; ++k) {
        const TrialResult r = RunTrial(**law, lot, route, k * std::numbers::pi / 6);
        ++runs;
        off_path += r.off_path_ticks;
        if (!r.reached) continue;
        ++reached;
        time_sum += r.time_s;
        time_max = std::max(time_max, r.time_s);
        cross_sum += r.mean_cross_track;
        cross_max = std::max(cross_max, r.max_cross_track);
        final_sum += r.final_error;
        reverse_sum += r.reverse_distance;
      }
    }
    const double n = reached > 0 ? reached : 1;
    std::printf("| %s | %d | %d | %.1f | %.1f | %.2f | %.2f | %.2f | %.1f units/run | %d |\n",
                name, runs, reached, time_sum / n, time_max, cross_sum / n, cross_max,
                final_sum / n, reverse_sum / n, off_path);
  }
  return 0;
}
