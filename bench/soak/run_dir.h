// A fresh run directory for a live benchmark, kept after the run so its logs
// and database can be read: <base>/<prefix>-XXXXXX.
#ifndef VALET_BENCH_SOAK_RUN_DIR_H_
#define VALET_BENCH_SOAK_RUN_DIR_H_

#include <string>

namespace valet::bench {

// Throws std::runtime_error when it cannot be made.
std::string MakeRunDir(const std::string& base, const std::string& prefix);

}  // namespace valet::bench

#endif  // VALET_BENCH_SOAK_RUN_DIR_H_
