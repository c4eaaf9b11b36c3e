// The ids of the lot's domain, shared by the lot, the store, the ledger, the
// audit and the manager: plain integers and strings, so this header pulls in
// nothing but <cstdint> and <string_view>.
#ifndef VALET_SERVER_DOMAIN_IDS_H_
#define VALET_SERVER_DOMAIN_IDS_H_

#include <cstdint>
#include <string_view>

namespace valet {

using VertexId = std::int32_t;  // as written in the lot's graph file (seed-16 is 1-based)
using GrantId = std::int64_t;
using RequestId = std::int64_t;
using AuditSeq = std::int64_t;
using Epoch = std::int64_t;
using RobotId = std::int32_t;  // the simulator's robot id (dss ids start at 0)

// The holder of an operator block. '#' cannot start a car id.
inline constexpr std::string_view kOperatorHolder = "#operator";

}  // namespace valet

#endif  // VALET_SERVER_DOMAIN_IDS_H_
