#include "msgs/strings.h"

namespace kinema::msgs {

std::string Trim(std::string_view s) {
  constexpr std::string_view kSpace = " \t\r";
  const size_t a = s.find_first_not_of(kSpace);
  if (a == std::string_view::npos) return "";
  return std::string(s.substr(a, s.find_last_not_of(kSpace) - a + 1));
}

std::string Join(const std::vector<std::string>& items, std::string_view separator) {
  std::string out;
  for (size_t i = 0; i < items.size(); ++i) {
    if (i > 0) out += separator;
    out += items[i];
  }
  return out;
}

}  // namespace kinema::msgs
