// Times as operators type and read them. The wire and the database carry
// milliseconds since the Unix epoch (UTC); people read local time and type
// either an RFC 3339 timestamp or "that long ago" ("15m", "2h", "1h30m").
#ifndef VALET_TOOLS_VALETCTL_TIME_TEXT_H_
#define VALET_TOOLS_VALETCTL_TIME_TEXT_H_

#include <cstdint>
#include <string>
#include <string_view>

#include "common/status.h"

namespace valet::ctl {

std::int64_t NowMs();

// "2025-03-04 12:34:56.789 CET": local time, for tables.
std::string LocalHumanTime(std::int64_t ms);

// "2025-03-04T11:34:56.789Z": UTC, for json and csv (and accepted back by
// ParseTimePoint, so a time copied from the output can be typed as a filter).
std::string Rfc3339Utc(std::int64_t ms);

// "15m" → 900000. Units ms, s, m, h, d; several may follow each other
// ("1h30m"). INVALID_ARGUMENT naming the text otherwise.
Result<std::int64_t> ParseDurationMs(std::string_view text);

// An RFC 3339 timestamp ("2025-03-04T12:34:56Z", "…56.5+01:00"; a space may
// replace the T) or a duration meaning that long before `now_ms`. Returns ms
// since the Unix epoch; INVALID_ARGUMENT naming the accepted forms otherwise.
Result<std::int64_t> ParseTimePoint(std::string_view text, std::int64_t now_ms);

}  // namespace valet::ctl

#endif  // VALET_TOOLS_VALETCTL_TIME_TEXT_H_
