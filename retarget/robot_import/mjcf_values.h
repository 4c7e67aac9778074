// Attribute values as MJCF writes them: number lists, their shortest exact text, whitespace.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace kinema::robot_import {

// The numbers of a whitespace-separated list ("0 -500 0"); nullopt when a token is no number.
// An empty or all-blank text is an empty list.
std::optional<std::vector<double>> ParseNumbers(std::string_view text);

// The shortest decimal text that reads back as exactly `value` ("43.010658..." as needed, "500",
// "0" for both zeros).
std::string FormatNumber(double value);
// FormatNumber of each, separated by one space.
std::string FormatNumbers(const std::vector<double>& values);

// `text` on one line: every run of whitespace one space, none at either end.
std::string CollapseWhitespace(std::string_view text);
// Whether `text` ends in a space, tab or line break.
bool EndsInWhitespace(std::string_view text);
// `text` without whitespace at its end.
std::string_view TrimEnd(std::string_view text);

}  // namespace kinema::robot_import
