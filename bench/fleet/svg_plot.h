// A grouped bar chart as a standalone SVG file: one group per (lot, cars),
// one bar per strategy. No plotting library: the file is a few rectangles.
#ifndef VALET_BENCH_FLEET_SVG_PLOT_H_
#define VALET_BENCH_FLEET_SVG_PLOT_H_

#include <string>
#include <vector>

namespace valet::bench {

struct BarGroup {
  std::string label;           // "seed-16, 5 cars"
  std::vector<double> values;  // one per series; NaN: no bar (stalled)
};

struct BarChart {
  std::string title;
  std::string y_label;
  std::vector<std::string> series;  // strategy names, in bar order
  std::vector<BarGroup> groups;
  double reference = 0;             // a dashed line (e.g. 1.0 = the lower bound); 0: none
};

// One SVG with the charts stacked. Throws std::runtime_error when the file cannot be written.
void WriteSvg(const std::string& file, const std::vector<BarChart>& charts);

}  // namespace valet::bench

#endif  // VALET_BENCH_FLEET_SVG_PLOT_H_
