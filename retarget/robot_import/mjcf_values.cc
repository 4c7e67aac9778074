#include "retarget/robot_import/mjcf_values.h"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace kinema::robot_import {
namespace {

bool IsSpace(char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; }

}  // namespace

std::optional<std::vector<double>> ParseNumbers(std::string_view text) {
  std::vector<double> values;
  size_t i = 0;
  while (i < text.size()) {
    while (i < text.size() && IsSpace(text[i])) ++i;
    if (i == text.size()) break;
    size_t end = i;
    while (end < text.size() && !IsSpace(text[end])) ++end;
    const std::string token(text.substr(i, end - i));
    char* stop = nullptr;
    const double value = std::strtod(token.c_str(), &stop);
    if (stop != token.c_str() + token.size()) return std::nullopt;
    values.push_back(value);
    i = end;
  }
  return values;
}

std::string FormatNumber(double value) {
  if (value == 0) return "0";
  // Plain decimals for ordinary magnitudes ("500", not "5e+02"), exponents only beyond them.
  const bool plain = std::abs(value) >= 1e-4 && std::abs(value) < 1e15;
  char buffer[40];
  for (int precision = 1; precision <= 17; ++precision) {
    std::snprintf(buffer, sizeof(buffer), "%.*g", precision, value);
    if (plain && std::strchr(buffer, 'e') != nullptr) continue;
    if (std::strtod(buffer, nullptr) == value) return buffer;
  }
  std::snprintf(buffer, sizeof(buffer), "%.17g", value);
  return buffer;
}

std::string FormatNumbers(const std::vector<double>& values) {
  std::string text;
  for (size_t i = 0; i < values.size(); ++i) {
    if (i > 0) text += ' ';
    text += FormatNumber(values[i]);
  }
  return text;
}

std::string CollapseWhitespace(std::string_view text) {
  std::string result;
  bool pending_space = false;
  for (char c : text) {
    if (IsSpace(c)) {
      pending_space = !result.empty();
      continue;
    }
    if (pending_space) result += ' ';
    pending_space = false;
    result += c;
  }
  return result;
}

bool EndsInWhitespace(std::string_view text) { return !text.empty() && IsSpace(text.back()); }

std::string_view TrimEnd(std::string_view text) {
  while (!text.empty() && IsSpace(text.back())) text.remove_suffix(1);
  return text;
}

}  // namespace kinema::robot_import
