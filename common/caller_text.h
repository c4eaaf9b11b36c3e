// A caller's text in Valet's answers: how an id from outside is named in an
// error message, and what a car id may look like. Used by the ledger's rules
// and the RPC layer alike, so it depends on nothing but Status.
#ifndef VALET_COMMON_CALLER_TEXT_H_
#define VALET_COMMON_CALLER_TEXT_H_

#include <string>
#include <string_view>

#include "common/status.h"

namespace valet {

// A caller's text (an id) for an error message: 'text' in quotes, cut to its
// first 64 characters with "... (N characters)" when longer, so a huge bad
// value is named without being echoed whole (gRPC carries the message in a
// trailer of a few KiB at most).
std::string QuoteForMessage(std::string_view text);

// Car ids are 1-64 letters, digits, '-', '_' or '.', starting with a letter
// or digit. INVALID_ARGUMENT naming `field` ("car_id", "hello.car_id") and
// saying what a valid id looks like, else OK.
Status CheckCarId(std::string_view field, std::string_view car_id);

}  // namespace valet

#endif  // VALET_COMMON_CALLER_TEXT_H_
