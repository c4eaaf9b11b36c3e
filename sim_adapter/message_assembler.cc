#include "sim_adapter/message_assembler.h"

#include <array>
#include <charconv>
#include <system_error>

#include "sim_adapter/protocol.h"

namespace valet::dss {
namespace {

bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

// The first two fields of `line` and whether there are more.
struct Head {
  std::string_view first;
  std::string_view second;
  bool more = false;
};

Head SplitHead(std::string_view line) {
  Head h;
  std::array<std::string_view*, 2> out = {&h.first, &h.second};
  size_t i = 0;
  for (int n = 0;; ++n) {
    while (i < line.size() && IsSpace(line[i])) ++i;
    if (i == line.size()) return h;
    if (n == 2) {
      h.more = true;
      return h;
    }
    size_t start = i;
    while (i < line.size() && !IsSpace(line[i])) ++i;
    *out[static_cast<size_t>(n)] = line.substr(start, i - start);
  }
}

bool IsKeyword(std::string_view word) {
  static constexpr std::array<std::string_view, 7> kKeywords = {
      "poses", "set", "place", "obstacle", "pause", "resume", "stats"};
  for (auto k : kKeywords) {
    if (word == k) return true;
  }
  return false;
}

}  // namespace

void MessageAssembler::Feed(std::string_view bytes) {
  while (!bytes.empty()) {
    size_t nl = bytes.find('\n');
    std::string_view chunk = bytes.substr(0, nl);
    if (!discarding_) {
      if (line_.size() + chunk.size() > kMaxLineBytes) {
        discarding_ = true;
        line_.clear();
        FlushPending();
        ready_.push_back(Status::InvalidArgument("line longer than " +
                                                 std::to_string(kMaxLineBytes) +
                                                 " bytes discarded"));
      } else {
        line_.append(chunk);
      }
    }
    if (nl == std::string_view::npos) return;
    if (!discarding_) OnLine(line_);
    line_.clear();
    discarding_ = false;
    bytes.remove_prefix(nl + 1);
  }
}

std::optional<Result<std::string>> MessageAssembler::Next() {
  if (ready_.empty()) return std::nullopt;
  Result<std::string> r = std::move(ready_.front());
  ready_.pop_front();
  return r;
}

void MessageAssembler::OnLine(std::string_view line) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  const Head head = SplitHead(line);
  if (head.first.empty()) return;  // blank line
  const bool keyword = IsKeyword(head.first);
  if (pending_lines_ > 0) {
    if (!keyword) {
      pending_ += '\n';
      pending_ += line;
      if (--pending_lines_ == 0) FlushPending();
      return;
    }
    FlushPending();  // truncated; the parser will say so
  }
  if ((head.first == "poses" || head.first == "set") && !head.more && !head.second.empty()) {
    int count = 0;
    auto [ptr, ec] =
        std::from_chars(head.second.data(), head.second.data() + head.second.size(), count);
    if (ec == std::errc() && ptr == head.second.data() + head.second.size() && count > 0 &&
        count <= kMaxRobotsPerMessage) {
      pending_.assign(line);
      pending_lines_ = count;
      return;
    }
  }
  ready_.push_back(std::string(line));
}

void MessageAssembler::FlushPending() {
  if (pending_.empty()) return;
  ready_.push_back(std::move(pending_));
  pending_.clear();
  pending_lines_ = 0;
}

}  // namespace valet::dss
