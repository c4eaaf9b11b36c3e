#include "bench/fleet/svg_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "common/xml_escape.h"

namespace valet::bench {
namespace {

const char* const kColours[] = {"#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e", "#e6ab02"};
constexpr double kWidth = 1000, kChartHeight = 320, kLeft = 70, kRight = 20, kTop = 40, kBottom = 70;

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

void Chart(std::ostream& out, const BarChart& chart, double y0) {
  double top = chart.reference;
  for (const BarGroup& g : chart.groups) {
    for (double v : g.values) {
      if (std::isfinite(v)) top = std::max(top, v);
    }
  }
  top = top <= 0 ? 1 : top * 1.1;
  const double plot_w = kWidth - kLeft - kRight, plot_h = kChartHeight - kTop - kBottom;
  const auto y = [&](double v) { return y0 + kTop + plot_h * (1 - v / top); };
  out << "<text x='" << kWidth / 2 << "' y='" << y0 + 22 << "' text-anchor='middle' font-size='15'>"
      << XmlEscape(chart.title) << "</text>\n";
  out << "<text x='16' y='" << y0 + kTop + plot_h / 2 << "' font-size='12' transform='rotate(-90 16 "
      << y0 + kTop + plot_h / 2 << ")' text-anchor='middle'>" << XmlEscape(chart.y_label)
      << "</text>\n";
  for (int i = 0; i <= 4; ++i) {
    const double v = top * i / 4;
    out << "<line x1='" << kLeft << "' x2='" << kWidth - kRight << "' y1='" << y(v) << "' y2='" << y(v)
        << "' stroke='#ddd'/><text x='" << kLeft - 6 << "' y='" << y(v) + 4
        << "' font-size='11' text-anchor='end'>" << Num(v) << "</text>\n";
  }
  if (chart.reference > 0) {
    out << "<line x1='" << kLeft << "' x2='" << kWidth - kRight << "' y1='" << y(chart.reference)
        << "' y2='" << y(chart.reference) << "' stroke='#333' stroke-dasharray='4 3'/>\n";
  }
  const double group_w = plot_w / std::max<std::size_t>(1, chart.groups.size());
  const double bar_w = group_w * 0.8 / std::max<std::size_t>(1, chart.series.size());
  for (std::size_t g = 0; g < chart.groups.size(); ++g) {
    const double gx = kLeft + group_w * static_cast<double>(g) + group_w * 0.1;
    for (std::size_t s = 0; s < chart.groups[g].values.size(); ++s) {
      const double v = chart.groups[g].values[s];
      const double x = gx + bar_w * static_cast<double>(s);
      if (!std::isfinite(v)) {
        out << "<text x='" << x + bar_w / 2 << "' y='" << y(0) - 4
            << "' font-size='10' text-anchor='middle'>×</text>\n";
        continue;
      }
      out << "<rect x='" << x << "' y='" << y(v) << "' width='" << bar_w * 0.92 << "' height='"
          << y(0) - y(v) << "' fill='" << kColours[s % 6] << "'><title>"
          << XmlEscape(chart.series[s]) << ": " << Num(v) << "</title></rect>\n";
    }
    out << "<text x='" << gx + group_w * 0.4 << "' y='" << y(0) + 16
        << "' font-size='11' text-anchor='middle'>" << XmlEscape(chart.groups[g].label)
        << "</text>\n";
  }
  for (std::size_t s = 0; s < chart.series.size(); ++s) {
    const double x = kLeft + 130 * static_cast<double>(s);
    out << "<rect x='" << x << "' y='" << y0 + kChartHeight - 30 << "' width='12' height='12' fill='"
        << kColours[s % 6] << "'/><text x='" << x + 16 << "' y='" << y0 + kChartHeight - 20
        << "' font-size='12'>" << XmlEscape(chart.series[s]) << "</text>\n";
  }
}

}  // namespace

void WriteSvg(const std::string& file, const std::vector<BarChart>& charts) {
  std::stringstream out;
  const double height = kChartHeight * static_cast<double>(charts.size());
  out << "<svg xmlns='http://www.w3.org/2000/svg' width='" << kWidth << "' height='" << height
      << "' font-family='sans-serif'>\n<rect width='100%' height='100%' fill='white'/>\n";
  for (std::size_t i = 0; i < charts.size(); ++i) Chart(out, charts[i], kChartHeight * static_cast<double>(i));
  out << "</svg>\n";
  const std::filesystem::path path(file);
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  std::ofstream f(file);
  f << out.str();
  if (!f) throw std::runtime_error("cannot write " + file);
}

}  // namespace valet::bench
