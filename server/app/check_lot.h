// valet-server --check-lot: load a lot file, report it, and say whether it is usable.
#ifndef VALET_SERVER_APP_CHECK_LOT_H_
#define VALET_SERVER_APP_CHECK_LOT_H_

#include <filesystem>
#include <ostream>

namespace valet {

// Prints the lot's summary to `out` and returns 0, or the error to `err` and returns 1.
int CheckLot(const std::filesystem::path& lot_file, std::ostream& out, std::ostream& err);

}  // namespace valet

#endif  // VALET_SERVER_APP_CHECK_LOT_H_
