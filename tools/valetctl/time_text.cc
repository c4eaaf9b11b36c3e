#include "tools/valetctl/time_text.h"

#include <chrono>
#include <cstdio>
#include <ctime>

namespace valet::ctl {
namespace {

std::string Bad(std::string_view text) {
  return "'" + std::string(text) +
         "' is not a time: give an RFC 3339 timestamp (2025-03-04T12:34:56Z, "
         "2025-03-04T13:34:56.250+01:00) or how long ago (90s, 15m, 2h, 1d, 1h30m)";
}

bool Digits(std::string_view s, std::size_t at, std::size_t n, int* out) {
  if (at + n > s.size()) return false;
  int v = 0;
  for (std::size_t i = at; i < at + n; ++i) {
    if (s[i] < '0' || s[i] > '9') return false;
    v = v * 10 + (s[i] - '0');
  }
  *out = v;
  return true;
}

// Splits ms into whole seconds and the millisecond part, rounding toward -inf
// so times before 1970 still print sensibly.
void Split(std::int64_t ms, std::time_t* seconds, int* millis) {
  std::int64_t s = ms / 1000;
  std::int64_t r = ms % 1000;
  if (r < 0) {
    r += 1000;
    s -= 1;
  }
  *seconds = static_cast<std::time_t>(s);
  *millis = static_cast<int>(r);
}

Result<std::int64_t> ParseRfc3339(std::string_view s) {
  // YYYY-MM-DDTHH:MM:SS[.fraction](Z|±HH:MM)
  int year = 0, month = 0, day = 0, hour = 0, minute = 0, second = 0;
  if (!Digits(s, 0, 4, &year) || s.size() < 20 || s[4] != '-' || !Digits(s, 5, 2, &month) ||
      s[7] != '-' || !Digits(s, 8, 2, &day) ||
      (s[10] != 'T' && s[10] != 't' && s[10] != ' ') || !Digits(s, 11, 2, &hour) ||
      s[13] != ':' || !Digits(s, 14, 2, &minute) || s[16] != ':' || !Digits(s, 17, 2, &second)) {
    return Status::InvalidArgument(Bad(s));
  }
  std::size_t at = 19;
  int millis = 0;
  if (at < s.size() && s[at] == '.') {
    ++at;
    int scale = 100;
    const std::size_t first = at;
    while (at < s.size() && s[at] >= '0' && s[at] <= '9') {
      millis += (s[at] - '0') * scale;
      scale /= 10;
      ++at;
    }
    if (at == first) return Status::InvalidArgument(Bad(s));
  }
  int offset_min = 0;
  if (at < s.size() && (s[at] == 'Z' || s[at] == 'z')) {
    ++at;
  } else if (at < s.size() && (s[at] == '+' || s[at] == '-')) {
    int oh = 0, om = 0;
    if (!Digits(s, at + 1, 2, &oh) || at + 3 >= s.size() || s[at + 3] != ':' ||
        !Digits(s, at + 4, 2, &om)) {
      return Status::InvalidArgument(Bad(s));
    }
    offset_min = (s[at] == '+' ? 1 : -1) * (oh * 60 + om);
    at += 6;
  } else {
    return Status::InvalidArgument(Bad(s) + " (the time zone, Z or ±HH:MM, is required)");
  }
  if (at != s.size() || month < 1 || month > 12 || day < 1 || day > 31 || hour > 23 ||
      minute > 59 || second > 60) {
    return Status::InvalidArgument(Bad(s));
  }
  std::tm tm{};
  tm.tm_year = year - 1900;
  tm.tm_mon = month - 1;
  tm.tm_mday = day;
  tm.tm_hour = hour;
  tm.tm_min = minute;
  tm.tm_sec = second;
  const std::time_t utc = timegm(&tm);
  return static_cast<std::int64_t>(utc) * 1000 + millis -
         static_cast<std::int64_t>(offset_min) * 60000;
}

}  // namespace

std::int64_t NowMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::string LocalHumanTime(std::int64_t ms) {
  std::time_t seconds = 0;
  int millis = 0;
  Split(ms, &seconds, &millis);
  std::tm tm{};
  localtime_r(&seconds, &tm);
  char date[32];
  char zone[16];
  std::strftime(date, sizeof date, "%Y-%m-%d %H:%M:%S", &tm);
  std::strftime(zone, sizeof zone, "%Z", &tm);
  char out[64];
  std::snprintf(out, sizeof out, "%s.%03d %s", date, millis, zone);
  return out;
}

std::string Rfc3339Utc(std::int64_t ms) {
  std::time_t seconds = 0;
  int millis = 0;
  Split(ms, &seconds, &millis);
  std::tm tm{};
  gmtime_r(&seconds, &tm);
  char date[32];
  std::strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%S", &tm);
  char out[48];
  std::snprintf(out, sizeof out, "%s.%03dZ", date, millis);
  return out;
}

Result<std::int64_t> ParseDurationMs(std::string_view text) {
  if (text.empty()) return Status::InvalidArgument(Bad(text));
  std::int64_t total = 0;
  std::size_t at = 0;
  while (at < text.size()) {
    std::int64_t n = 0;
    const std::size_t first = at;
    while (at < text.size() && text[at] >= '0' && text[at] <= '9') {
      if (n > 1'000'000'000'000) return Status::InvalidArgument(Bad(text) + " (too long)");
      n = n * 10 + (text[at] - '0');
      ++at;
    }
    if (at == first) return Status::InvalidArgument(Bad(text));
    std::int64_t unit = 0;
    if (text.substr(at, 2) == "ms") {
      unit = 1;
      at += 2;
    } else if (at < text.size()) {
      switch (text[at]) {
        case 's': unit = 1000; break;
        case 'm': unit = 60'000; break;
        case 'h': unit = 3'600'000; break;
        case 'd': unit = 86'400'000; break;
        default: break;
      }
      if (unit != 0) ++at;
    }
    if (unit == 0) return Status::InvalidArgument(Bad(text) + " (each number needs a unit)");
    total += n * unit;
  }
  return total;
}

Result<std::int64_t> ParseTimePoint(std::string_view text, std::int64_t now_ms) {
  if (text.size() >= 10 && text[4] == '-') return ParseRfc3339(text);
  VALET_ASSIGN_OR_RETURN(auto ago, ParseDurationMs(text));
  return now_ms - ago;
}

}  // namespace valet::ctl
