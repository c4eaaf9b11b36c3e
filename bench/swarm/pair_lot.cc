#include "bench/swarm/pair_lot.h"

#include <cmath>
#include <fstream>
#include <stdexcept>
#include <unordered_set>

#include "server/lot/lot_writer.h"

namespace valet::bench {
namespace {

void WriteFile(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  if (!out.flush()) throw std::runtime_error("cannot write " + path);
}

}  // namespace

std::string WritePairLot(const std::string& dir, int cars) {
  // A square grid of 2·cars points: the arena is 100 units wide whatever
  // the count, so the spacing (and the radius, a quarter of it) shrinks.
  const int side = static_cast<int>(std::ceil(std::sqrt(2.0 * cars)));
  const int columns = side + side % 2;  // even: a pair never wraps a row
  const double spacing = 100.0 / columns;
  std::vector<Vertex> vertices;
  for (int i = 0; i < 2 * cars; ++i) {
    Vertex v;
    v.id = i + 1;
    v.position = {spacing * (i % columns + 0.5), spacing * (i / columns + 0.5)};
    v.role = Role::kParking;
    v.neighbours = {i % 2 == 0 ? v.id + 1 : v.id - 1};
    vertices.push_back(std::move(v));
  }
  Policy policy;
  policy.vertex_radius = spacing / 4;
  const std::string name = "swarm-pairs-" + std::to_string(cars);
  auto lot = Lot::Build(name, std::move(vertices), policy);
  if (!lot.ok()) throw std::runtime_error("pair lot: " + lot.status().ToString());
  WriteFile(dir + "/" + name + ".graph", FormatGraph(*lot));
  const std::string toml = dir + "/" + name + ".toml";
  WriteFile(toml, FormatLotToml(*lot, name + ".graph"));
  return toml;
}

std::vector<VertexPair> DisjointRolePairs(const Lot& lot) {
  std::vector<VertexPair> pairs;
  std::unordered_set<VertexId> used;
  for (const Vertex& v : lot.vertices()) {
    if (v.role == Role::kNone || used.count(v.id) > 0) continue;
    for (VertexId n : v.neighbours) {
      const Vertex* w = lot.Find(n);
      if (w == nullptr || w->role == Role::kNone || used.count(n) > 0 || !lot.Adjacent(n, v.id)) continue;
      used.insert(v.id);
      used.insert(n);
      pairs.emplace_back(v.id, n);
      break;
    }
  }
  return pairs;
}

}  // namespace valet::bench
