// The dashboard's page (HTML, CSS, JavaScript), embedded at build time from
// tools/valetctl/dashboard/page/ by cmake/EmbedDashboard.cmake.
#ifndef VALET_TOOLS_VALETCTL_DASHBOARD_ASSETS_H_
#define VALET_TOOLS_VALETCTL_DASHBOARD_ASSETS_H_

#include <span>
#include <string_view>

namespace valet::ctl::dashboard {

struct Asset {
  std::string_view path;          // "/index.html"
  std::string_view content_type;  // "text/html; charset=utf-8"
  std::string_view content;
};

std::span<const Asset> Assets();

}  // namespace valet::ctl::dashboard

#endif  // VALET_TOOLS_VALETCTL_DASHBOARD_ASSETS_H_
