// Turns a TCP byte stream into whole dss messages, however the stream was cut
// into reads.
//
// Messages are newline-terminated lines ('\r' before '\n' is dropped). A line
// `poses N` or `set K` holding nothing but the keyword and a count 1..1024
// opens a multi-line message that takes the next N non-blank lines; every
// other line is a message by itself. A multi-line message interrupted by a
// line that starts with a keyword is handed out as it stands, so the parser
// reports it as truncated and the interrupting message is not lost.
#ifndef VALET_SIM_ADAPTER_MESSAGE_ASSEMBLER_H_
#define VALET_SIM_ADAPTER_MESSAGE_ASSEMBLER_H_

#include <cstddef>
#include <deque>
#include <optional>
#include <string>
#include <string_view>

#include "common/status.h"

namespace valet::dss {

class MessageAssembler {
 public:
  // Longer lines are dropped (with an error) instead of buffered without end.
  // 1024 robots in one `poses` line take about 200 KB.
  static constexpr size_t kMaxLineBytes = 256 * 1024;

  void Feed(std::string_view bytes);

  // The next complete message (its lines joined by '\n', no trailing newline),
  // an error for an over-long line, or nullopt when more bytes are needed.
  std::optional<Result<std::string>> Next();

  // True when part of a message has been received but not completed (for
  // example, a peer that disconnected mid-line).
  bool HasPartialMessage() const { return !line_.empty() || discarding_ || pending_lines_ > 0; }

 private:
  void OnLine(std::string_view line);
  void FlushPending();

  std::string line_;         // bytes of the current, unterminated line
  bool discarding_ = false;  // inside an over-long line: drop until '\n'
  std::string pending_;      // a multi-line message being collected
  int pending_lines_ = 0;    // lines still expected for pending_
  std::deque<Result<std::string>> ready_;
};

}  // namespace valet::dss

#endif  // VALET_SIM_ADAPTER_MESSAGE_ASSEMBLER_H_
