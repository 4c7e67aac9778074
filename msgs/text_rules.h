// The rules for text on the wire: UTF-8 for every string, the stream id alphabet, prompts.
//
// Each check returns "" when the text follows its rule, else what is wrong, naming the
// offending byte's position and value (made printable), e.g.
//   "byte 3 (\x00) is not allowed in a stream id: expected ASCII letters, digits, '_', '-' or '.'"
// The decoders turn these into DecodeErrors naming the field; a client can check its input
// with them before sending.
#pragma once

#include <string>
#include <string_view>

namespace kinema::msgs {

// Well-formed UTF-8 (RFC 3629): no overlong forms, no UTF-16 surrogates (U+D800..U+DFFF), no
// code point beyond U+10FFFF, no truncated or stray sequence.
std::string Utf8Problem(std::string_view text);

// A stream id: 1 to kMaxStreamIdBytes (msgs/limits.h) bytes of ASCII letters, digits, '_', '-'
// and '.', not starting with '.' or '-': usable as a file name on every node.
std::string StreamIdProblem(std::string_view id);
bool IsStreamIdByte(char c);

// A prompt: at most kMaxPromptBytes bytes of UTF-8 without control characters (C0, DEL, C1:
// also no tab or newline) and not blank (not only white space, Unicode's spaces included).
// The empty prompt is allowed here (a command says whether it needs one).
std::string PromptProblem(std::string_view text);

}  // namespace kinema::msgs
