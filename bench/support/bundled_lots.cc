#include "bench/support/bundled_lots.h"

#include <sstream>
#include <stdexcept>

#include "server/lot/lot_file.h"

namespace valet::bench {

std::string LotFile(const std::string& name_or_path) {
  if (name_or_path.size() > 5 && name_or_path.ends_with(".toml")) return name_or_path;
  return std::string(VALET_SOURCE_DIR) + "/lots/" + name_or_path + ".toml";
}

Lot LoadLot(const std::string& name_or_path) {
  auto lot = LoadLotFile(LotFile(name_or_path));
  if (!lot.ok()) throw std::runtime_error(lot.status().ToString());
  return std::move(lot).value();
}

std::vector<std::string> SplitList(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

}  // namespace valet::bench
