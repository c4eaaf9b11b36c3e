#include "common/caller_text.h"

#include <algorithm>
#include <cctype>

namespace valet {

std::string QuoteForMessage(std::string_view text) {
  constexpr std::size_t kShown = 64;
  if (text.size() <= kShown) return "'" + std::string(text) + "'";
  return "'" + std::string(text.substr(0, kShown)) + "...' (" + std::to_string(text.size()) +
         " characters)";
}

Status CheckCarId(std::string_view field, std::string_view car_id) {
  const auto word = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) != 0; };
  const bool valid = !car_id.empty() && car_id.size() <= 64 && word(car_id.front()) &&
                     std::all_of(car_id.begin(), car_id.end(), [&](char c) {
                       return word(c) || c == '-' || c == '_' || c == '.';
                     });
  if (valid) return Status::Ok();
  const std::string rule = "use 1-64 letters, digits, '-', '_' or '.', starting with a letter or digit";
  if (car_id.empty()) return Status::InvalidArgument(std::string(field) + " is empty: " + rule);
  return Status::InvalidArgument(std::string(field) + " " + QuoteForMessage(car_id) +
                                 " is invalid: " + rule);
}

}  // namespace valet
