// Small string helpers shared by every library (the one place they are written).
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace kinema::msgs {

inline bool StartsWith(std::string_view s, std::string_view prefix) {
  return s.substr(0, prefix.size()) == prefix;
}

inline bool EndsWith(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

inline bool Contains(std::string_view s, std::string_view part) {
  return s.find(part) != std::string_view::npos;
}

// `s` without leading and trailing spaces, tabs and carriage returns.
std::string Trim(std::string_view s);

// The items separated by `separator`: Join({"a", "b"}) is "a, b".
std::string Join(const std::vector<std::string>& items, std::string_view separator = ", ");

}  // namespace kinema::msgs
