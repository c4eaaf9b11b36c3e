#include "server/app/check_lot.h"

#include "server/lot/lot_file.h"
#include "server/lot/summary.h"

namespace valet {

int CheckLot(const std::filesystem::path& lot_file, std::ostream& out, std::ostream& err) {
  Result<Lot> lot = LoadLotFile(lot_file);
  if (!lot.ok()) {
    err << "valet-server: " << lot.status().ToString() << "\n";
    return 1;
  }
  out << SummarizeLot(*lot);
  return 0;
}

}  // namespace valet
