#include "server/lot/generator.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

namespace valet {
namespace {

// Arena layout, in sim units (see the picture in generator.h).
constexpr double kLeftSpineX = 8.0;
constexpr double kRightSpineX = 96.0;
constexpr double kAisleBandBottom = 10.0;
constexpr double kAisleBandTop = 98.0;
constexpr Point kEntrance{8.0, 4.0};
constexpr Point kDropoff{3.0, 4.0};
constexpr Point kPickup{13.0, 4.0};
// With bays > 1: the frontage road and the bays hanging below it.
constexpr double kFrontageY = 7.0;
constexpr double kBayY = 2.0;
constexpr double kBayHalfWidth = 3.0;  // D and U sit this far left and right of their E
// A lane vertex and its two leaves take three "rows", so aisles of about
// three times as many lane vertices as there are aisles space vertices evenly.
constexpr double kVerticesPerAisleSquared = 9.0;
constexpr double kMaxVertexRadius = 4.0;
constexpr double kRadiusPerSpacing = 0.45;  // keeps neighbouring radii apart

// SplitMix64: tiny, fully specified, so lots are identical everywhere.
class Random {
 public:
  explicit Random(std::uint64_t seed) : state_(seed) {}
  std::uint64_t Next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  std::size_t Below(std::size_t n) { return static_cast<std::size_t>(Next() % n); }

 private:
  std::uint64_t state_;
};

double Round3(double v) { return std::round(v * 1000.0) / 1000.0; }

struct ProtoVertex {
  Point position;
  Role role = Role::kNone;
  std::vector<std::size_t> neighbours;
  bool removed = false;
};

class LayoutBuilder {
 public:
  std::size_t Add(Point p, Role role = Role::kNone) {
    vertices_.push_back({{Round3(p.x), Round3(p.y)}, role, {}, false});
    return vertices_.size() - 1;
  }
  void Join(std::size_t a, std::size_t b) {
    vertices_[a].neighbours.push_back(b);
    vertices_[b].neighbours.push_back(a);
  }
  void Remove(std::size_t leaf) {
    vertices_[leaf].removed = true;
    for (std::size_t n : vertices_[leaf].neighbours) {
      auto& back = vertices_[n].neighbours;
      back.erase(std::find(back.begin(), back.end(), leaf));
    }
  }
  ProtoVertex& operator[](std::size_t i) { return vertices_[i]; }

  // Ids 1..N in insertion order, skipping removed vertices.
  std::vector<Vertex> Finish() const {
    std::vector<VertexId> id(vertices_.size(), 0);
    VertexId next = 1;
    for (std::size_t i = 0; i < vertices_.size(); ++i) {
      if (!vertices_[i].removed) id[i] = next++;
    }
    std::vector<Vertex> out;
    for (std::size_t i = 0; i < vertices_.size(); ++i) {
      if (vertices_[i].removed) continue;
      Vertex v{id[i], vertices_[i].position, vertices_[i].role, {}};
      for (std::size_t n : vertices_[i].neighbours) v.neighbours.push_back(id[n]);
      out.push_back(std::move(v));
    }
    return out;
  }

 private:
  std::vector<ProtoVertex> vertices_;
};

}  // namespace

Status CheckGeneratorOptions(const GeneratorOptions& options) {
  if (options.bays < kMinBays || options.bays > kMaxBays) {
    return Status::InvalidArgument("bays must be " + std::to_string(kMinBays) + ".." + std::to_string(kMaxBays) +
                                   ", got " + std::to_string(options.bays));
  }
  const int n = std::clamp(options.target_vertices, kMinGeneratedVertices, kMaxGeneratedVertices);
  const int needed = kMinGeneratedVertices + 3 * (options.bays - 1);
  if (n < needed) {
    return Status::InvalidArgument(std::to_string(options.bays) + " bays need at least " + std::to_string(needed) +
                                   " vertices, got " + std::to_string(n));
  }
  return Status::Ok();
}

Result<Lot> TryGenerateLot(const GeneratorOptions& options) {
  VALET_RETURN_IF_ERROR(CheckGeneratorOptions(options));
  return GenerateLot(options);
}

Lot GenerateLot(const GeneratorOptions& options) {
  assert(CheckGeneratorOptions(options).ok());
  const int n = std::clamp(options.target_vertices, kMinGeneratedVertices, kMaxGeneratedVertices);
  const int bays = std::clamp(options.bays, kMinBays, kMaxBays);
  // Vertices: entrance, drop-off, pick-up per bay; two spine junctions per
  // aisle; three per lane vertex (itself and two leaves).
  const int fixed = 3 * bays;
  int aisles = std::max(1, static_cast<int>(std::lround(std::sqrt(n / kVerticesPerAisleSquared))));
  auto lanes_needed = [&](int a) { return (n - fixed - 2 * a + 2) / 3; };  // ceil
  while (aisles > 1 && lanes_needed(aisles) < aisles) --aisles;
  const int lanes = lanes_needed(aisles);
  const int pillars = fixed + 2 * aisles + 3 * lanes - n;
  assert(pillars >= 0 && pillars <= 2);

  const double pitch = (kAisleBandTop - kAisleBandBottom) / aisles;
  const double leaf_offset = pitch / 3.0;
  const int longest_aisle = (lanes + aisles - 1) / aisles;
  const double lane_step = (kRightSpineX - kLeftSpineX) / (longest_aisle + 1);

  LayoutBuilder layout;
  std::vector<std::size_t> entrances;
  if (bays == 1) {
    const std::size_t entrance = layout.Add(kEntrance);
    layout.Join(entrance, layout.Add(kDropoff, Role::kDropoff));
    layout.Join(entrance, layout.Add(kPickup, Role::kPickup));
    entrances.push_back(entrance);
  } else {
    for (int b = 0; b < bays; ++b) {
      const double x = kLeftSpineX + (kRightSpineX - kLeftSpineX) * b / (bays - 1);
      const std::size_t entrance = layout.Add({x, kFrontageY});
      layout.Join(entrance, layout.Add({x - kBayHalfWidth, kBayY}, Role::kDropoff));
      layout.Join(entrance, layout.Add({x + kBayHalfWidth, kBayY}, Role::kPickup));
      if (!entrances.empty()) layout.Join(entrances.back(), entrance);
      entrances.push_back(entrance);
    }
  }
  std::vector<std::size_t> leaves;
  std::size_t below_left = entrances.front();
  std::size_t below_right = 0;
  for (int a = 0; a < aisles; ++a) {
    const double y = kAisleBandBottom + pitch * (a + 0.5);
    const int count = lanes / aisles + (a < lanes % aisles ? 1 : 0);
    const std::size_t left = layout.Add({kLeftSpineX, y});
    layout.Join(below_left, left);
    std::size_t previous = left;
    for (int k = 0; k < count; ++k) {
      const double x = kLeftSpineX + (kRightSpineX - kLeftSpineX) * (k + 1) / (count + 1);
      const std::size_t lane = layout.Add({x, y});
      layout.Join(previous, lane);
      for (double dy : {-leaf_offset, leaf_offset}) {
        const std::size_t leaf = layout.Add({x, y + dy}, Role::kParking);
        layout.Join(lane, leaf);
        leaves.push_back(leaf);
      }
      previous = lane;
    }
    const std::size_t right = layout.Add({kRightSpineX, y});
    layout.Join(previous, right);
    if (a > 0) layout.Join(below_right, right);
    if (a == 0 && bays > 1) layout.Join(entrances.back(), right);  // the frontage road's right end
    below_left = left;
    below_right = right;
  }

  // Partial Fisher–Yates: the first pillars + charging leaves of the shuffle.
  Random random(options.seed);
  const std::size_t charging = static_cast<std::size_t>(std::clamp(n / 250, 2, 32));
  const std::size_t picks = static_cast<std::size_t>(pillars) + charging;
  assert(picks <= leaves.size());
  for (std::size_t i = 0; i < picks; ++i) {
    std::swap(leaves[i], leaves[i + random.Below(leaves.size() - i)]);
  }
  for (std::size_t i = 0; i < static_cast<std::size_t>(pillars); ++i) layout.Remove(leaves[i]);
  for (std::size_t i = static_cast<std::size_t>(pillars); i < picks; ++i) layout[leaves[i]].role = Role::kCharging;

  Policy policy;
  const double spacing = std::min({leaf_offset, lane_step, kEntrance.x - kDropoff.x});
  policy.vertex_radius = std::floor(std::min(kMaxVertexRadius, kRadiusPerSpacing * spacing) * 1000.0) / 1000.0;

  std::string name = "gen-" + std::to_string(n) + "-seed-" + std::to_string(options.seed);
  if (bays > 1) name += "-bays-" + std::to_string(bays);
  Result<Lot> lot = Lot::Build(name, layout.Finish(), policy);
  assert(lot.ok() && "the generator built an invalid lot");
  return std::move(lot).value();
}

}  // namespace valet
