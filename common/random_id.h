// Identifiers that must not repeat across processes or restarts (session
// ids, a car process's instance id): 128 random bits as 32 hex digits.
#ifndef VALET_COMMON_RANDOM_ID_H_
#define VALET_COMMON_RANDOM_ID_H_

#include <string>

namespace valet {

// Thread-safe: each thread draws from its own generator, seeded from the
// operating system's entropy.
std::string RandomHexId();

}  // namespace valet

#endif  // VALET_COMMON_RANDOM_ID_H_
