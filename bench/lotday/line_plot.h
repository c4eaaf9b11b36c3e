// Line charts as a standalone SVG file: one chart per (lot, scenario,
// cars), one line of points per policy. No plotting library.
#ifndef VALET_BENCH_LOTDAY_LINE_PLOT_H_
#define VALET_BENCH_LOTDAY_LINE_PLOT_H_

#include <string>
#include <utility>
#include <vector>

namespace valet::bench::lotday {

struct LineSeries {
  std::string name;                               // "baseline"
  std::vector<std::pair<double, double>> points;  // (x, y), drawn in x order
};

struct LineChart {
  std::string title;
  std::string x_label;
  std::string y_label;
  std::vector<LineSeries> series;
};

// Throws std::runtime_error when the file cannot be written.
void WriteLineSvg(const std::string& file, const std::vector<LineChart>& charts);

}  // namespace valet::bench::lotday

#endif  // VALET_BENCH_LOTDAY_LINE_PLOT_H_
