// Identifiers that must not repeat across processes or restarts (session
// ids, a car process's instance id): 128 random bits as 32 hex digits.
#ifndef VALET_COMMON_RANDOM_ID_H_
#define VALET_COMMON_RANDOM_ID_H_

#include <string>

namespace valet {

// 32 lower-case hex digits from OpenSSL's RAND_bytes, a CSPRNG seeded from
// the operating system's entropy: ids cannot be predicted from earlier ones,
// and 128 bits do not repeat in practice. Thread-safe. Aborts the process if
// RAND_bytes fails (no id is better than one that might repeat).
std::string RandomHexId();

}  // namespace valet

#endif  // VALET_COMMON_RANDOM_ID_H_
