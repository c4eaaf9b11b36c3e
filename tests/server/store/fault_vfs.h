// A SQLite VFS that passes everything to the default one, except that it can
// fail the Nth write or sync (once, or from then on), the way SQLite's own
// tests inject I/O errors. Register once; open a store with vfs = kFaultVfs.
#ifndef VALET_TESTS_SERVER_STORE_FAULT_VFS_H_
#define VALET_TESTS_SERVER_STORE_FAULT_VFS_H_

#include <cstdint>

namespace valet::testing {

inline constexpr const char* kFaultVfs = "valet-fault";

enum class FaultOp { kWrite, kSync };
enum class FaultMode { kOnce, kAlways };

// Registers the VFS (idempotent).
void RegisterFaultVfs();

// Fails the `nth` (1-based) call of `op` from now on; `mode` kAlways keeps
// failing every later one. Disarm() stops injecting.
void ArmFault(FaultOp op, std::int64_t nth, FaultMode mode);
void DisarmFault();
// How many faults were injected since the last ArmFault.
std::int64_t FaultsInjected();

}  // namespace valet::testing

#endif  // VALET_TESTS_SERVER_STORE_FAULT_VFS_H_
