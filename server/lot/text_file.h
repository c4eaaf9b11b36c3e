// Whole-file reads for the loaders, failing as a Status rather than a stream state.
#ifndef VALET_SERVER_LOT_TEXT_FILE_H_
#define VALET_SERVER_LOT_TEXT_FILE_H_

#include <filesystem>
#include <string>

#include "common/status.h"

namespace valet {

// NOT_FOUND "cannot read FILE: REASON" when the file cannot be opened or read.
Result<std::string> ReadTextFile(const std::filesystem::path& path);

}  // namespace valet

#endif  // VALET_SERVER_LOT_TEXT_FILE_H_
