// valet-lotgen --vertices N --seed S [--bays B] --out lots/gen-N
// writes lots/gen-N.graph and lots/gen-N.toml (the lot file names the graph
// by its bare file name, so the pair can be moved together).
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <utility>

#include <CLI/CLI.hpp>

#include "server/lot/generator.h"
#include "server/lot/lot_writer.h"

namespace {

bool WriteFile(const std::filesystem::path& path, const std::string& content) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << content;
  out.close();
  if (!out) std::cerr << "valet-lotgen: cannot write " << path.string() << "\n";
  return static_cast<bool>(out);
}

}  // namespace

int main(int argc, char** argv) {
  valet::GeneratorOptions options;
  std::string out;
  CLI::App app{"valet-lotgen: write a generated parking lot (graph + lot file)"};
  app.add_option("--vertices", options.target_vertices, "number of vertices")
      ->required()
      ->check(CLI::Range(valet::kMinGeneratedVertices, valet::kMaxGeneratedVertices));
  app.add_option("--seed", options.seed, "seed; the same seed gives the same files")->capture_default_str();
  app.add_option("--bays", options.bays,
                 "entrance lanes: B drop-off and B pick-up vertices on a frontage road along the lot's bottom edge")
      ->capture_default_str()
      ->check(CLI::Range(valet::kMinBays, valet::kMaxBays));
  app.add_option("--out", out, "output path without extension, e.g. lots/gen-200")->required();
  CLI11_PARSE(app, argc, argv);

  valet::Result<valet::Lot> generated = valet::TryGenerateLot(options);
  if (!generated.ok()) {
    std::cerr << "valet-lotgen: " << generated.status().message() << "\n";
    return 2;
  }
  const valet::Lot lot = std::move(generated).value();
  const std::filesystem::path base(out);
  const std::filesystem::path graph = base.string() + ".graph";
  const std::filesystem::path toml = base.string() + ".toml";
  if (!WriteFile(graph, valet::FormatGraph(lot))) return 1;
  if (!WriteFile(toml, valet::FormatLotToml(lot, graph.filename().string()))) return 1;
  std::cout << "valet-lotgen: wrote " << graph.string() << " and " << toml.string() << " (" << lot.vertices().size()
            << " vertices, " << lot.edge_count() << " edges)\n";
  return 0;
}
