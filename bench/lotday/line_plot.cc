#include "bench/lotday/line_plot.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "common/xml_escape.h"

namespace valet::bench::lotday {
namespace {

constexpr double kWidth = 820;
constexpr double kChartHeight = 300;
constexpr double kLeft = 70;
constexpr double kRight = 150;
constexpr double kTop = 40;
constexpr double kBottom = 45;
const char* const kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b"};

// 1, 2 or 5 times a power of ten, giving about `ticks` steps over `span`.
double NiceStep(double span, int ticks) {
  if (span <= 0) return 1;
  const double raw = span / ticks;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * p >= raw) return m * p;
  }
  return 10 * p;
}

std::string Num(double v) {
  std::ostringstream s;
  s.precision(4);
  s << v;
  return s.str();
}

void Chart(std::ostream& out, const LineChart& c, double y0) {
  double x_min = std::numeric_limits<double>::infinity(), x_max = -x_min, y_max = 0;
  for (const LineSeries& s : c.series) {
    for (const auto& [x, y] : s.points) {
      x_min = std::min(x_min, x);
      x_max = std::max(x_max, x);
      y_max = std::max(y_max, y);
    }
  }
  if (!std::isfinite(x_min)) x_min = 0, x_max = 1;
  if (x_max <= x_min) x_max = x_min + 1;
  const double y_step = NiceStep(y_max > 0 ? y_max : 1, 5);
  const double y_top = std::max(y_step, std::ceil(y_max / y_step) * y_step);
  const double plot_w = kWidth - kLeft - kRight;
  const double plot_h = kChartHeight - kTop - kBottom;
  auto px = [&](double x) { return kLeft + (x - x_min) / (x_max - x_min) * plot_w; };
  auto py = [&](double y) { return y0 + kTop + plot_h - y / y_top * plot_h; };

  out << "<text x=\"" << kLeft << "\" y=\"" << y0 + 22 << "\" font-size=\"15\" font-weight=\"bold\">"
      << XmlEscape(c.title) << "</text>\n";
  for (double y = 0; y <= y_top + 1e-9; y += y_step) {
    out << "<line x1=\"" << kLeft << "\" x2=\"" << kLeft + plot_w << "\" y1=\"" << py(y) << "\" y2=\"" << py(y)
        << "\" stroke=\"#ddd\"/>\n";
    out << "<text x=\"" << kLeft - 6 << "\" y=\"" << py(y) + 4 << "\" font-size=\"11\" text-anchor=\"end\">"
        << Num(y) << "</text>\n";
  }
  const double x_step = NiceStep(x_max - x_min, 8);
  for (double x = std::ceil(x_min / x_step) * x_step; x <= x_max + 1e-9; x += x_step) {
    out << "<text x=\"" << px(x) << "\" y=\"" << y0 + kTop + plot_h + 16
        << "\" font-size=\"11\" text-anchor=\"middle\">" << Num(x) << "</text>\n";
  }
  out << "<rect x=\"" << kLeft << "\" y=\"" << y0 + kTop << "\" width=\"" << plot_w << "\" height=\"" << plot_h
      << "\" fill=\"none\" stroke=\"#333\"/>\n";
  out << "<text x=\"" << kLeft + plot_w / 2 << "\" y=\"" << y0 + kChartHeight - 8
      << "\" font-size=\"12\" text-anchor=\"middle\">" << XmlEscape(c.x_label) << "</text>\n";
  out << "<text transform=\"translate(16," << y0 + kTop + plot_h / 2
      << ") rotate(-90)\" font-size=\"12\" text-anchor=\"middle\">" << XmlEscape(c.y_label) << "</text>\n";
  for (std::size_t i = 0; i < c.series.size(); ++i) {
    const char* colour = kColours[i % std::size(kColours)];
    std::vector<std::pair<double, double>> pts = c.series[i].points;
    std::sort(pts.begin(), pts.end());
    if (!pts.empty()) {
      out << "<polyline fill=\"none\" stroke=\"" << colour << "\" stroke-width=\"1.5\" points=\"";
      for (const auto& [x, y] : pts) out << px(x) << "," << py(y) << " ";
      out << "\"/>\n";
    }
    const double ly = y0 + kTop + 14 + 18.0 * static_cast<double>(i);
    out << "<line x1=\"" << kLeft + plot_w + 12 << "\" x2=\"" << kLeft + plot_w + 32 << "\" y1=\"" << ly
        << "\" y2=\"" << ly << "\" stroke=\"" << colour << "\" stroke-width=\"3\"/>\n";
    out << "<text x=\"" << kLeft + plot_w + 38 << "\" y=\"" << ly + 4 << "\" font-size=\"12\">"
        << XmlEscape(c.series[i].name) << "</text>\n";
  }
}

}  // namespace

void WriteLineSvg(const std::string& file, const std::vector<LineChart>& charts) {
  const std::filesystem::path path(file);
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  std::ofstream out(file, std::ios::trunc);
  const double height = kChartHeight * static_cast<double>(std::max<std::size_t>(1, charts.size()));
  out << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << kWidth << "\" height=\"" << height
      << "\" viewBox=\"0 0 " << kWidth << " " << height << "\" font-family=\"sans-serif\">\n"
      << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  for (std::size_t i = 0; i < charts.size(); ++i) Chart(out, charts[i], kChartHeight * static_cast<double>(i));
  out << "</svg>\n";
  out.close();
  if (!out) throw std::runtime_error("cannot write " + file);
}

}  // namespace valet::bench::lotday
