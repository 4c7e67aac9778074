#include "msgs/text_rules.h"

#include <cstdint>

#include "msgs/limits.h"
#include "msgs/wire/reader.h"

namespace kinema::msgs {
namespace {

// One decoded UTF-8 sequence: its code point and length, or what is wrong with it.
struct CodePoint {
  uint32_t value = 0;
  size_t length = 1;
  const char* problem = nullptr;
};

bool IsContinuation(unsigned char c) { return (c & 0xc0) == 0x80; }

// The sequence starting at text[at] (RFC 3629, table 3-7 of the Unicode standard).
CodePoint DecodeAt(std::string_view text, size_t at) {
  const auto byte = [&](size_t i) { return static_cast<unsigned char>(text[at + i]); };
  const unsigned char lead = byte(0);
  CodePoint cp;
  if (lead < 0x80) {
    cp.value = lead;
    return cp;
  }
  if (IsContinuation(lead)) {
    cp.problem = "a continuation byte without a lead byte";
    return cp;
  }
  if (lead == 0xc0 || lead == 0xc1) {
    cp.problem = "an overlong encoding";
    return cp;
  }
  if (lead > 0xf4) {
    cp.problem = lead < 0xf8 ? "a code point beyond U+10FFFF" : "a byte that UTF-8 never uses";
    return cp;
  }
  const size_t length = lead < 0xe0 ? 2 : lead < 0xf0 ? 3 : 4;
  for (size_t i = 1; i < length; ++i) {
    if (at + i >= text.size() || !IsContinuation(byte(i))) {
      cp.problem = "a truncated sequence";
      return cp;
    }
  }
  uint32_t value = lead & (0x7f >> length);
  for (size_t i = 1; i < length; ++i) value = (value << 6) | (byte(i) & 0x3f);
  cp.value = value;
  cp.length = length;
  if ((length == 3 && value < 0x800) || (length == 4 && value < 0x10000)) {
    cp.problem = "an overlong encoding";
  } else if (value >= 0xd800 && value <= 0xdfff) {
    cp.problem = "a UTF-16 surrogate";
  } else if (value > 0x10ffff) {
    cp.problem = "a code point beyond U+10FFFF";
  }
  return cp;
}

// "byte 3 (\xed\xa0\x80)": the position and the bytes of the sequence starting there.
std::string ByteAt(std::string_view text, size_t at, size_t length) {
  return "byte " + std::to_string(at) + " (" + wire::Printable(text.substr(at, length)) + ")";
}

// Unicode's White_Space property, outside the control characters.
bool IsSpace(uint32_t c) {
  return c == 0x20 || c == 0xa0 || c == 0x1680 || (c >= 0x2000 && c <= 0x200a) || c == 0x2028 ||
         c == 0x2029 || c == 0x202f || c == 0x205f || c == 0x3000;
}

bool IsControl(uint32_t c) { return c < 0x20 || (c >= 0x7f && c <= 0x9f); }

}  // namespace

std::string Utf8Problem(std::string_view text) {
  for (size_t at = 0; at < text.size();) {
    const CodePoint cp = DecodeAt(text, at);
    if (cp.problem != nullptr) {
      return "invalid UTF-8 at " + ByteAt(text, at, cp.length) + ": " + cp.problem;
    }
    at += cp.length;
  }
  return "";
}

bool IsStreamIdByte(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
         c == '-' || c == '.';
}

std::string StreamIdProblem(std::string_view id) {
  if (id.empty()) return "expected a stream id, found an empty string";
  if (id.size() > kMaxStreamIdBytes) {
    return "expected a stream id of at most " + std::to_string(kMaxStreamIdBytes) +
           " bytes, found " + std::to_string(id.size());
  }
  for (size_t i = 0; i < id.size(); ++i) {
    if (!IsStreamIdByte(id[i])) {
      return ByteAt(id, i, 1) +
             " is not allowed in a stream id: expected ASCII letters, digits, '_', '-' or '.'";
    }
  }
  if (id[0] == '.' || id[0] == '-') {
    return ByteAt(id, 0, 1) + ": a stream id may not start with '.' or '-'";
  }
  return "";
}

std::string PromptProblem(std::string_view text) {
  if (text.size() > kMaxPromptBytes) {
    return "expected a prompt of at most " + std::to_string(kMaxPromptBytes) + " bytes, found " +
           std::to_string(text.size());
  }
  bool blank = true;
  for (size_t at = 0; at < text.size();) {
    const CodePoint cp = DecodeAt(text, at);
    if (cp.problem != nullptr) {
      return "invalid UTF-8 at " + ByteAt(text, at, cp.length) + ": " + cp.problem;
    }
    if (IsControl(cp.value)) {
      return ByteAt(text, at, cp.length) + " is a control character, not allowed in a prompt";
    }
    blank = blank && IsSpace(cp.value);
    at += cp.length;
  }
  if (!text.empty() && blank) return "expected a prompt, found only white space";
  return "";
}

}  // namespace kinema::msgs
