#include "server/lot/summary.h"

#include <sstream>
#include <vector>

namespace valet {
namespace {

constexpr std::size_t kMaxListedRuns = 12;

// "1-3 7 8 10-12 … (+40 more)": runs of consecutive ids, cut after kMaxListedRuns.
std::string IdList(const std::vector<VertexId>& ids) {
  if (ids.empty()) return "-";
  std::ostringstream out;
  std::size_t runs = 0;
  std::size_t i = 0;
  while (i < ids.size() && runs < kMaxListedRuns) {
    std::size_t j = i;
    while (j + 1 < ids.size() && ids[j + 1] == ids[j] + 1) ++j;
    if (j < i + 2) j = i;  // "2 3" reads better than "2-3"
    if (runs > 0) out << ' ';
    out << ids[i];
    if (j > i) out << '-' << ids[j];
    ++runs;
    i = j + 1;
  }
  if (i < ids.size()) out << " … (+" << ids.size() - i << " more)";
  return out.str();
}

}  // namespace

std::string SummarizeLot(const Lot& lot) {
  const auto& vertices = lot.vertices();
  std::ostringstream out;
  out << "lot " << lot.name() << ": " << vertices.size() << " vertices (ids " << vertices.front().id << ".."
      << vertices.back().id << "), " << lot.edge_count() << " edges"
      << (lot.policy().one_way_lanes ? " (one-way lanes allowed)" : " (two-way lanes)")
      << (lot.policy().pipelining ? ", pipelined grants" : ", whole-path grants") << "\n";

  std::vector<std::string> warnings;
  for (Role role : {Role::kDropoff, Role::kPickup, Role::kCharging, Role::kParking}) {
    const std::vector<VertexId> ids = lot.WithRole(role);
    std::string label(RoleName(role));
    label += ":";
    label.resize(15, ' ');
    out << "  " << label << ids.size() << ": " << IdList(ids) << "\n";
    if (ids.empty()) warnings.push_back("no " + std::string(RoleName(role)) + " vertex");
    for (VertexId id : ids) {
      if (lot.IsIntersection(id)) {
        warnings.push_back("vertex " + std::to_string(id) + " is an intersection but has role " +
                           std::string(RoleName(role)) + ": a car standing there blocks traffic");
      }
    }
  }
  const std::vector<VertexId> lanes = lot.WithRole(Role::kNone);
  std::vector<VertexId> intersections;
  for (const Vertex& v : vertices) {
    if (lot.IsIntersection(v.id)) intersections.push_back(v.id);
  }
  out << "  no role:       " << lanes.size() << ": " << IdList(lanes) << "\n";
  out << "  intersections: " << intersections.size() << ": " << IdList(intersections) << "\n";

  const auto parts = lot.Components();
  if (parts.size() == 1) {
    out << "  connected:     yes\n";
  } else {
    out << "  connected:     no, " << parts.size() << " parts (largest " << parts.front().size() << ")\n";
    for (std::size_t p = 1; p < parts.size() && p <= kMaxListedRuns; ++p) {
      out << "    part " << p + 1 << ": " << IdList(parts[p]) << "\n";
    }
    warnings.push_back("the lot is disconnected: cars cannot reach every vertex");
  }

  const Policy& policy = lot.policy();
  out << "  policy:        battery_low=" << policy.battery_low << " battery_charged=" << policy.battery_charged
      << " obstruction_timeout_s=" << policy.obstruction_timeout_s
      << " heartbeat_timeout_s=" << policy.heartbeat_timeout_s << "\n"
      << "                 vertex_radius=" << policy.vertex_radius
      << " ir_obstruction_threshold=" << policy.ir_obstruction_threshold
      << " max_wheel_speed=" << policy.max_wheel_speed
      << " max_deviation=" << policy.max_deviation
      << " one_way_lanes=" << (policy.one_way_lanes ? "true" : "false") << "\n";

  for (std::size_t w = 0; w < warnings.size() && w < kMaxListedRuns; ++w) {
    out << "  warning: " << warnings[w] << "\n";
  }
  if (warnings.size() > kMaxListedRuns) {
    out << "  warning: … (+" << warnings.size() - kMaxListedRuns << " more)\n";
  }
  return out.str();
}

}  // namespace valet
