// Malformed and edge-case input against the real nodes, over real sockets.
//
// A corpus of motion commands, most built byte by byte (duplicate and integer keys, invalid and
// overlong UTF-8, control characters, ids at and over the limit, every field with wrong types
// and out-of-range numbers, truncated msgpack, several frames, requests over the size limit),
// each with what must happen to it, goes to a kinema_generation process on a REQ socket. Every
// request must get a reply that says accepted or not with a reason naming the problem; the
// valid edge cases (an id of exactly the limit, a prompt of exactly the limit, prompts in other
// scripts) must be accepted; afterwards the node still starts a stream and its status counts
// every rejection exactly. Then malformed smpl_frame messages go to a kinema_retarget process,
// which must count each in decode_errors and keep retargeting.
#include <gtest/gtest.h>
#include <signal.h>
#include <stdlib.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>

#include "msgs/limits.h"
#include "msgs/motion_command.h"
#include "msgs/node_status.h"
#include "msgs/robot_description.h"
#include "msgs/smpl_frame.h"
#include "msgs/smpl_skeleton.h"
#include "msgs/topics.h"
#include "msgs/transport.h"
#include "tests/support/child_process.h"
#include "tests/support/generation_node_command.h"

namespace kinema {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

// ---- msgpack, byte by byte --------------------------------------------------------------------

std::string BigEndian(uint64_t value, int bytes) {
  std::string out;
  for (int i = bytes - 1; i >= 0; --i) out.push_back(static_cast<char>((value >> (8 * i)) & 0xff));
  return out;
}

// A string of any bytes (no UTF-8 check: that is the point).
std::string S(std::string_view text) {
  const size_t n = text.size();
  std::string out;
  if (n < 32) {
    out.push_back(static_cast<char>(0xa0 | n));
  } else if (n < 256) {
    out = "\xd9" + BigEndian(n, 1);
  } else if (n < 65536) {
    out = "\xda" + BigEndian(n, 2);
  } else {
    out = "\xdb" + BigEndian(n, 4);
  }
  return out + std::string(text);
}

std::string U(uint64_t value) {
  if (value < 128) return std::string(1, static_cast<char>(value));
  return "\xcf" + BigEndian(value, 8);
}

std::string I(int64_t value) {
  if (value >= 0) return U(static_cast<uint64_t>(value));
  if (value >= -32) return std::string(1, static_cast<char>(value));
  return "\xd3" + BigEndian(static_cast<uint64_t>(value), 8);
}

std::string F32(float value) {
  uint32_t bits;
  std::memcpy(&bits, &value, sizeof(bits));
  return "\xca" + BigEndian(bits, 4);
}

std::string F64(double value) {
  uint64_t bits;
  std::memcpy(&bits, &value, sizeof(bits));
  return "\xcb" + BigEndian(bits, 8);
}

std::string Bool(bool value) { return value ? "\xc3" : "\xc2"; }
const std::string kNil = "\xc0";

std::string Bin(std::string_view bytes) {
  return "\xc4" + BigEndian(bytes.size(), 1) + std::string(bytes);
}

std::string ArrayHeader(size_t n) {
  if (n < 16) return std::string(1, static_cast<char>(0x90 | n));
  if (n < 65536) return "\xdc" + BigEndian(n, 2);
  return "\xdd" + BigEndian(n, 4);
}

std::string Array(const std::vector<std::string>& elements) {
  std::string out = ArrayHeader(elements.size());
  for (const std::string& e : elements) out += e;
  return out;
}

std::string F32Array(size_t n, float value) {
  std::string out = ArrayHeader(n);
  for (size_t i = 0; i < n; ++i) out += F32(value);
  return out;
}

// A map as entries of encoded keys and values, in order, repeats and all.
struct Entry {
  std::string key;  // encoded
  std::string value;
};
using Entries = std::vector<Entry>;

std::string MapHeader(size_t n) {
  if (n < 16) return std::string(1, static_cast<char>(0x80 | n));
  return "\xde" + BigEndian(n, 2);
}

std::string Map(const Entries& entries) {
  std::string out = MapHeader(entries.size());
  for (const Entry& e : entries) out += e.key + e.value;
  return out;
}

// ---- commands -----------------------------------------------------------------------------------

constexpr int kTextWidth = 768;  // the random model's text feature

// A valid start of stream `stream`.
Entries Start(const std::string& stream = "edge") {
  return {{S("type"), S("motion_command")},
          {S("v"), U(1)},
          {S("stream"), S(stream)},
          {S("action"), S("start")},
          {S("text"), S("a person walks forward")},
          {S("max_duration"), F32(0.5f)}};
}

// `entries` with `key` set to `value` (replaced, or appended when absent).
Entries With(Entries entries, const std::string& key, const std::string& value) {
  for (Entry& e : entries) {
    if (e.key == S(key)) {
      e.value = value;
      return entries;
    }
  }
  entries.push_back({S(key), value});
  return entries;
}

Entries Without(Entries entries, const std::string& key) {
  Entries out;
  for (const Entry& e : entries) {
    if (e.key != S(key)) out.push_back(e);
  }
  return out;
}

Entries Plus(Entries entries, const std::string& key, const std::string& value) {
  entries.push_back({key, value});
  return entries;
}

std::string Cmd(const Entries& entries) { return Map(entries); }

// What must happen to a request.
enum class Outcome {
  kAccepted,
  kMalformed,  // does not decode: "malformed command: <field>: <problem>" (decode_errors)
  kRefused,    // decodes, but the node refuses it (its model, its streams)
  kOversized,  // over the request limit: answered by the transport
  kFrames,     // not one frame: answered by the transport
};

struct Case {
  std::string name;
  std::vector<std::string> frames;  // the request's frames (one, unless testing that)
  Outcome outcome;
  std::string reason;  // a substring of the reply's reason ("" when accepted: anything)
};

std::string Repeat(std::string_view unit, size_t times) {
  std::string out;
  for (size_t i = 0; i < times; ++i) out += unit;
  return out;
}

// A valid command of exactly `bytes` bytes: a start with an unknown key that pads it.
std::string StartOfSize(size_t bytes) {
  const std::string base = Cmd(Plus(Start(), S("pad"), S("")));
  // The pad value's header grows with its length (str32: 5 bytes, vs fixstr: 1).
  const size_t text = bytes - (base.size() - 1) - 5;
  return Cmd(Plus(Start(), S("pad"), "\xdb" + BigEndian(text, 4) + std::string(text, 'p')));
}

std::vector<Case> Corpus() {
  using O = Outcome;
  const auto one = [](const Entries& e) { return std::vector<std::string>{Cmd(e)}; };
  const auto raw = [](const std::string& bytes) { return std::vector<std::string>{bytes}; };
  const std::string valid = Cmd(Start());
  std::vector<Case> c;

  // The transport: frames and size.
  c.push_back({"empty body", raw(""), O::kMalformed, "motion_command: empty message"});
  c.push_back({"two frames", {valid, valid}, O::kFrames, "expected one frame, found 2"});
  c.push_back({"three frames", {valid, "", "x"}, O::kFrames, "expected one frame, found 3"});
  c.push_back({"an empty second frame", {valid, ""}, O::kFrames, "expected one frame, found 2"});
  c.push_back({"2 MiB request", raw(Cmd(With(Start(), "text", S(std::string(2 << 20, 'a'))))),
               O::kOversized, "bytes exceeds the limit of 1048576 bytes"});
  c.push_back({"one byte over the request limit", raw(StartOfSize(msgs::kMaxRequestBytes + 1)),
               O::kOversized, "request of 1048577 bytes exceeds the limit of 1048576 bytes"});
  c.push_back(
      {"exactly the request limit", raw(StartOfSize(msgs::kMaxRequestBytes)), O::kAccepted, ""});

  // Not msgpack, not a map, not whole.
  c.push_back({"reserved byte", raw("\xc1"), O::kMalformed, "malformed msgpack"});
  c.push_back({"truncated command", raw(valid.substr(0, valid.size() / 2)), O::kMalformed,
               "truncated msgpack"});
  c.push_back({"truncated header", raw("\xdb\x00\x00"), O::kMalformed, "truncated msgpack"});
  c.push_back(
      {"trailing bytes", raw(valid + std::string(1, '\0')), O::kMalformed, "1 trailing bytes"});
  c.push_back({"two commands in one frame", raw(valid + valid), O::kMalformed, "trailing bytes"});
  c.push_back({"an array", raw(Array({S("motion_command"), U(1)})), O::kMalformed,
               "motion_command.message: expected a map, found an array of 2"});
  c.push_back({"a string", raw(S("start")), O::kMalformed, "expected a map, found a string"});
  c.push_back({"an integer", raw(U(7)), O::kMalformed, "expected a map, found integer 7"});
  c.push_back({"nil", raw(kNil), O::kMalformed, "expected a map, found nil"});
  c.push_back({"an extension value", raw("\xd4\x01\x02"), O::kMalformed,
               "expected a map, found an extension value"});
  c.push_back(
      {"an empty map", raw(Map({})), O::kMalformed, "motion_command.type: missing required key"});
  c.push_back({"plain text", raw("start a person walks"), O::kMalformed, "motion_command"});
  std::string deep = U(1);
  for (int i = 0; i < 9; ++i) deep = Map({{S("d"), deep}});
  c.push_back({"nesting too deep", one(With(Start(), "options", deep)), O::kMalformed,
               "nesting deeper than 8"});
  c.push_back({"a declared size beyond the message", raw("\x81\xa4text\xdd\xff\xff\xff\xff"),
               O::kMalformed, "declared container size exceeds the message size"});

  // The envelope.
  c.push_back({"wrong type", one(With(Start(), "type", S("smpl_frame"))), O::kMalformed,
               "motion_command.type: expected \"motion_command\", found \"smpl_frame\""});
  c.push_back(
      {"type an integer", one(With(Start(), "type", U(5))), O::kMalformed, "found integer 5"});
  c.push_back({"type with control bytes", one(With(Start(), "type", S("motion\x1b[2J"))),
               O::kMalformed, "found \"motion\\x1b[2J\""});
  c.push_back({"type missing", one(Without(Start(), "type")), O::kMalformed,
               "motion_command.type: missing required key"});
  c.push_back({"v missing", one(Without(Start(), "v")), O::kMalformed,
               "motion_command.v: missing required key"});
  c.push_back({"newer v", one(With(Start(), "v", U(2))), O::kMalformed,
               "message is version 2 but this software only supports versions 1 to 1"});
  c.push_back({"v zero", one(With(Start(), "v", U(0))), O::kMalformed, "message is version 0"});
  c.push_back({"v negative", one(With(Start(), "v", I(-1))), O::kMalformed,
               "motion_command.v: expected a non-negative integer, found integer -1"});
  c.push_back({"v a string", one(With(Start(), "v", S("1"))), O::kMalformed,
               "expected a non-negative integer, found a string of 1 bytes"});
  c.push_back({"v huge", one(With(Start(), "v", U(UINT64_MAX))), O::kMalformed,
               "message is version 18446744073709551615"});
  c.push_back({"v a float", one(With(Start(), "v", F64(1.0))), O::kMalformed,
               "expected a non-negative integer, found number"});

  // Keys.
  c.push_back({"duplicate stream", one(Plus(Start(), S("stream"), S("other"))), O::kMalformed,
               "motion_command: duplicate key \"stream\""});
  c.push_back({"duplicate type", one(Plus(Start(), S("type"), S("motion_command"))), O::kMalformed,
               "duplicate key \"type\""});
  c.push_back({"duplicate text, same value",
               one(Plus(Start(), S("text"), S("a person walks forward"))), O::kMalformed,
               "duplicate key \"text\""});
  c.push_back({"duplicate unknown key", one(Plus(Plus(Start(), S("x"), U(1)), S("x"), U(1))),
               O::kMalformed, "duplicate key \"x\""});
  c.push_back({"integer key", one(Plus(Start(), U(1), S("x"))), O::kMalformed,
               "motion_command: expected string keys, found the key integer 1"});
  c.push_back({"negative integer key", one(Plus(Start(), I(-1), S("x"))), O::kMalformed,
               "found the key integer -1"});
  c.push_back({"nil key", one(Plus(Start(), kNil, S("x"))), O::kMalformed, "found the key nil"});
  c.push_back({"binary key", one(Plus(Start(), Bin("abc"), S("x"))), O::kMalformed,
               "found the key binary of 3 bytes"});
  c.push_back({"array key", one(Plus(Start(), Array({S("a")}), S("x"))), O::kMalformed,
               "found the key an array of 1"});
  c.push_back({"key of invalid UTF-8", one(Plus(Start(), S("k\xff"), S("x"))), O::kMalformed,
               "the key \"k\\xff\": invalid UTF-8 at byte 1"});
  c.push_back({"unknown key, invalid UTF-8 value", one(With(Start(), "future", S("\xc3"))),
               O::kMalformed, "motion_command.future: invalid UTF-8 at byte 0"});
  c.push_back({"unknown keys", one(With(With(Start(), "future", S("x")), "z", Array({U(1)}))),
               O::kAccepted, ""});

  // options.
  c.push_back({"options: integer key", one(With(Start(), "options", Map({{U(3), S("x")}}))),
               O::kMalformed,
               "motion_command.options: expected string keys, found the key integer 3"});
  c.push_back({"options: duplicate key",
               one(With(Start(), "options", Map({{S("a"), U(1)}, {S("a"), U(2)}}))), O::kMalformed,
               "motion_command.options: duplicate key \"a\""});
  c.push_back(
      {"options: nested duplicate",
       one(With(Start(), "options", Map({{S("inner"), Map({{S("k"), U(1)}, {S("k"), U(1)}})}}))),
       O::kMalformed, "motion_command.options.inner: duplicate key \"k\""});
  c.push_back({"options: nested integer key in an array",
               one(With(Start(), "options", Map({{S("list"), Array({Map({{U(0), U(0)}})})}}))),
               O::kMalformed, "motion_command.options.list[0]: expected string keys"});
  c.push_back({"options: an array", one(With(Start(), "options", Array({}))), O::kMalformed,
               "motion_command.options: expected a map, found an array of 0"});
  c.push_back({"options: a string", one(With(Start(), "options", S("fast"))), O::kMalformed,
               "motion_command.options: expected a map, found a string"});
  c.push_back({"options: invalid UTF-8 value",
               one(With(Start(), "options", Map({{S("k"), S("\xe0\x80\x80")}}))), O::kMalformed,
               "motion_command.options.k: invalid UTF-8 at byte 0 (\\xe0\\x80\\x80): an overlong "
               "encoding"});
  c.push_back({"options: empty", one(With(Start(), "options", Map({}))), O::kAccepted, ""});
  c.push_back({"options: nested junk",
               one(With(Start(), "options",
                        Map({{S("a"), Array({U(1), kNil, Bool(true), F64(1e300), Bin("\xff")})},
                             {S("b"), Map({{S("c"), S("\xe6\xad\xa9")}})}}))),
               O::kAccepted, ""});
  c.push_back({"options: nil (absent)", one(With(Start(), "options", kNil)), O::kAccepted, ""});

  // stream.
  c.push_back({"stream missing", one(Without(Start(), "stream")), O::kMalformed,
               "motion_command.stream: missing required key"});
  c.push_back({"stream nil", one(With(Start(), "stream", kNil)), O::kMalformed,
               "motion_command.stream: missing required key"});
  c.push_back({"stream empty", one(Start("")), O::kMalformed,
               "motion_command.stream: expected a stream id, found an empty string"});
  c.push_back({"stream of exactly 64 bytes", one(Start(std::string(msgs::kMaxStreamIdBytes, 'L'))),
               O::kAccepted, ""});
  c.push_back({"stream of 65 bytes", one(Start(std::string(65, 'L'))), O::kMalformed,
               "motion_command.stream: expected at most 64 bytes, found 65"});
  c.push_back({"stream of 256 bytes", one(Start(std::string(256, 'L'))), O::kMalformed,
               "expected at most 64 bytes, found 256"});
  c.push_back({"stream with NUL", one(Start(std::string("a\0b", 3))), O::kMalformed,
               "motion_command.stream: byte 1 (\\x00) is not allowed in a stream id"});
  c.push_back(
      {"stream with a space", one(Start("a b")), O::kMalformed, "byte 1 ( ) is not allowed"});
  c.push_back(
      {"stream with a slash", one(Start("runs/a")), O::kMalformed, "byte 4 (/) is not allowed"});
  c.push_back(
      {"stream with a newline", one(Start("a\n")), O::kMalformed, "byte 1 (\\x0a) is not allowed"});
  c.push_back(
      {"stream with ESC", one(Start("\x1b[31m")), O::kMalformed, "byte 0 (\\x1b) is not allowed"});
  c.push_back({"stream ..", one(Start("..")), O::kMalformed, "may not start with '.' or '-'"});
  c.push_back({"stream .hidden", one(Start(".hidden")), O::kMalformed, "may not start with"});
  c.push_back({"stream -rf", one(Start("-rf")), O::kMalformed, "byte 0 (-): a stream id may not"});
  c.push_back({"stream of invalid UTF-8", one(Start("x\xff")), O::kMalformed,
               "motion_command.stream: invalid UTF-8 at byte 1 (\\xff)"});
  c.push_back({"stream overlong UTF-8", one(Start("\xc0\xae")), O::kMalformed,
               "invalid UTF-8 at byte 0 (\\xc0): an overlong encoding"});
  c.push_back({"stream of valid non-ASCII UTF-8", one(Start("caf\xc3\xa9")), O::kMalformed,
               "byte 3 (\\xc3) is not allowed in a stream id"});
  c.push_back({"stream an integer", one(With(Start(), "stream", U(5))), O::kMalformed,
               "motion_command.stream: expected a string, found integer 5"});
  c.push_back({"stream an array", one(With(Start(), "stream", Array({S("a")}))), O::kMalformed,
               "expected a string, found an array of 1"});
  c.push_back({"stream binary", one(With(Start(), "stream", Bin("ab"))), O::kMalformed,
               "expected a string, found binary of 2 bytes"});
  c.push_back({"stream of the whole alphabet", one(Start("Az09_.-x")), O::kAccepted, ""});
  c.push_back({"stream _", one(Start("_")), O::kAccepted, ""});

  // action.
  c.push_back({"action missing", one(Without(Start(), "action")), O::kMalformed,
               "motion_command.action: missing required key"});
  c.push_back(
      {"action unknown", one(With(Start(), "action", S("jump"))), O::kMalformed,
       "motion_command.action: expected \"start\", \"append\" or \"stop\", found \"jump\""});
  c.push_back({"action upper case", one(With(Start(), "action", S("START"))), O::kMalformed,
               "found \"START\""});
  c.push_back({"action with NUL", one(With(Start(), "action", S(std::string("start\0", 6)))),
               O::kMalformed, "found \"start\\x00\""});
  c.push_back({"action too long", one(With(Start(), "action", S(std::string(17, 'a')))),
               O::kMalformed, "motion_command.action: expected at most 16 bytes, found 17"});
  c.push_back({"action a bool", one(With(Start(), "action", Bool(true))), O::kMalformed,
               "expected a string, found true"});

  // text.
  c.push_back({"start without text", one(Without(Start(), "text")), O::kMalformed,
               "motion_command.text: expected a prompt for \"start\", found none"});
  c.push_back({"append with empty text",
               one(With(With(Start(), "action", S("append")), "text", S(""))), O::kMalformed,
               "expected a prompt for \"append\", found none"});
  c.push_back({"text of spaces", one(With(Start(), "text", S("     "))), O::kMalformed,
               "motion_command.text: expected a prompt, found only white space"});
  c.push_back(
      {"text of one space", one(With(Start(), "text", S(" "))), O::kMalformed, "only white space"});
  c.push_back({"text of ideographic spaces",
               one(With(Start(), "text", S("\xe3\x80\x80\xe3\x80\x80"))), O::kMalformed,
               "only white space"});
  c.push_back({"text of no-break and em spaces",
               one(With(Start(), "text", S("\xc2\xa0\xe2\x80\x83 "))), O::kMalformed,
               "only white space"});
  c.push_back({"text with a tab", one(With(Start(), "text", S("a\tperson"))), O::kMalformed,
               "motion_command.text: byte 1 (\\x09) is a control character"});
  c.push_back({"text with a newline", one(With(Start(), "text", S("walk\nrun"))), O::kMalformed,
               "byte 4 (\\x0a) is a control character"});
  c.push_back({"text with NUL", one(With(Start(), "text", S(std::string("walk\0", 5)))),
               O::kMalformed, "byte 4 (\\x00) is a control character"});
  c.push_back({"text with DEL", one(With(Start(), "text", S("walk\x7f"))), O::kMalformed,
               "(\\x7f) is a control character"});
  c.push_back({"text with C1 NEL", one(With(Start(), "text", S("walk\xc2\x85"))), O::kMalformed,
               "byte 4 (\\xc2\\x85) is a control character"});
  c.push_back({"text with a terminal escape", one(With(Start(), "text", S("\x1b]0;pwned\x07"))),
               O::kMalformed, "byte 0 (\\x1b) is a control character"});
  c.push_back({"text of a lone 0xff", one(With(Start(), "text", S("walk \xff"))), O::kMalformed,
               "invalid UTF-8 at byte 5 (\\xff): a byte that UTF-8 never uses"});
  c.push_back({"text overlong 2 bytes", one(With(Start(), "text", S("\xc0\xaf"))), O::kMalformed,
               "an overlong encoding"});
  c.push_back({"text overlong 3 bytes", one(With(Start(), "text", S("\xe0\x80\xaf"))),
               O::kMalformed, "an overlong encoding"});
  c.push_back({"text overlong 4 bytes", one(With(Start(), "text", S("\xf0\x82\x82\xac"))),
               O::kMalformed, "an overlong encoding"});
  c.push_back({"text with a surrogate", one(With(Start(), "text", S("a \xed\xa0\x80"))),
               O::kMalformed, "a UTF-16 surrogate"});
  c.push_back({"text beyond U+10FFFF", one(With(Start(), "text", S("\xf4\x90\x80\x80"))),
               O::kMalformed, "a code point beyond U+10FFFF"});
  c.push_back({"text truncated sequence", one(With(Start(), "text", S("walks \xe6\xad"))),
               O::kMalformed, "invalid UTF-8 at byte 6 (\\xe6): a truncated sequence"});
  c.push_back({"text stray continuation", one(With(Start(), "text", S("\x80walk"))), O::kMalformed,
               "a continuation byte without a lead byte"});
  c.push_back({"text of 1025 bytes", one(With(Start(), "text", S(std::string(1025, 'a')))),
               O::kMalformed, "motion_command.text: expected at most 1024 bytes, found 1025"});
  c.push_back({"text of 4096 bytes", one(With(Start(), "text", S(std::string(4096, 'a')))),
               O::kMalformed, "found 4096"});
  c.push_back({"text an integer", one(With(Start(), "text", U(3))), O::kMalformed,
               "motion_command.text: expected a string, found integer 3"});
  c.push_back({"text an array", one(With(Start(), "text", Array({S("walk")}))), O::kMalformed,
               "expected a string, found an array of 1"});
  c.push_back({"text binary", one(With(Start(), "text", Bin("walk"))), O::kMalformed,
               "expected a string, found binary of 4 bytes"});
  const std::string words = Repeat("walk ", 204) + "walk";  // 1024 bytes
  c.push_back(
      {"text of exactly 1024 bytes", one(With(Start(), "text", S(words))), O::kAccepted, ""});
  // 1024 bytes: 339 3-byte characters, then " walks!".
  std::string kana = Repeat("\xe6\xad\xa9", 339) + " walks!";
  c.push_back({"text of exactly 1024 bytes of kana", one(With(Start(), "text", S(kana))),
               O::kAccepted, ""});
  // Well-formed, but the default model knows no word of them: refused by the model, not the wire.
  c.push_back({"text in Japanese",
               one(With(Start(), "text", S("\xe4\xba\xba\xe3\x81\x8c\xe6\xad\xa9\xe3\x81\x8f"))),
               O::kRefused, "no word the model knows in the prompt (unknown: "});
  c.push_back({"text in Russian",
               one(With(Start(), "text",
                        S("\xd1\x87\xd0\xb5\xd0\xbb\xd0\xbe\xd0\xb2\xd0\xb5\xd0\xba "
                          "\xd0\xb8\xd0\xb4\xd1\x91\xd1\x82"))),
               O::kRefused, "no word the model knows in the prompt (unknown: "});
  c.push_back(
      {"text in Arabic",
       one(With(Start(), "text", S("\xd8\xb4\xd8\xae\xd8\xb5 \xd9\x8a\xd9\x85\xd8\xb4\xd9\x8a"))),
       O::kRefused, "no word the model knows in the prompt (unknown: "});
  c.push_back({"text in Greek with a combining mark",
               one(With(Start(), "text", S("\xce\xb1\xcc\x81 walks"))), O::kAccepted, ""});
  c.push_back({"text with emoji", one(With(Start(), "text", S("a person walks \xf0\x9f\x9a\xb6"))),
               O::kAccepted, ""});
  c.push_back({"text with U+10FFFF", one(With(Start(), "text", S("walk \xf4\x8f\xbf\xbf"))),
               O::kAccepted, ""});
  c.push_back({"text with surrounding spaces", one(With(Start(), "text", S("  a person waves  "))),
               O::kAccepted, ""});
  c.push_back({"stop with a control character in its text",
               one(With(With(Start(), "action", S("stop")), "text", S("\x01"))), O::kMalformed,
               "is a control character"});

  // embedding.
  c.push_back({"embedding empty", one(With(Start(), "embedding", Array({}))), O::kMalformed,
               "motion_command.embedding: expected a non-empty array"});
  c.push_back({"embedding with NaN",
               one(With(Start(), "embedding", Array({F32(0), F32(std::nanf(""))}))), O::kMalformed,
               "motion_command.embedding: element 1: expected a finite number"});
  c.push_back(
      {"embedding with Inf",
       one(With(Start(), "embedding", Array({F64(std::numeric_limits<double>::infinity())}))),
       O::kMalformed, "element 0: expected a finite number"});
  c.push_back({"embedding beyond float32", one(With(Start(), "embedding", Array({F64(1e300)}))),
               O::kMalformed, "beyond the float32 range"});
  c.push_back({"embedding of strings", one(With(Start(), "embedding", Array({S("0.5")}))),
               O::kMalformed, "element 0: expected a number, found a string"});
  c.push_back({"embedding too long", one(With(Start(), "embedding", F32Array(16385, 0.0f))),
               O::kMalformed,
               "expected an array of at most 16384 numbers, found an array of 16385"});
  c.push_back({"embedding a map", one(With(Start(), "embedding", Map({}))), O::kMalformed,
               "found a map of 0"});
  c.push_back({"embedding of the wrong width", one(With(Start(), "embedding", F32Array(10, 0.1f))),
               O::kRefused, "the embedding has 10 values; the model's text feature has 768"});
  c.push_back({"embedding instead of text",
               one(With(Without(Start(), "text"), "embedding", F32Array(kTextWidth, 0.03f))),
               O::kAccepted, ""});

  // seed.
  c.push_back({"seed negative", one(With(Start(), "seed", I(-1))), O::kMalformed,
               "motion_command.seed: expected a non-negative integer, found integer -1"});
  c.push_back({"seed a float", one(With(Start(), "seed", F64(1.5))), O::kMalformed,
               "motion_command.seed: expected a non-negative integer, found number"});
  c.push_back({"seed a string", one(With(Start(), "seed", S("7"))), O::kMalformed,
               "expected a non-negative integer, found a string"});
  c.push_back({"seed 2^64-1", one(With(Start(), "seed", U(UINT64_MAX))), O::kAccepted, ""});
  c.push_back({"seed 0", one(With(Start(), "seed", U(0))), O::kAccepted, ""});
  c.push_back({"seed on append", one(With(With(Start(), "action", S("append")), "seed", U(3))),
               O::kRefused, "guidance_scale and seed are set per stream, at start"});

  // guidance.
  c.push_back({"guidance NaN", one(With(Start(), "guidance", F32(std::nanf("")))), O::kMalformed,
               "motion_command.guidance: expected a finite number"});
  c.push_back({"guidance +Inf",
               one(With(Start(), "guidance", F32(std::numeric_limits<float>::infinity()))),
               O::kMalformed, "expected a finite number"});
  c.push_back({"guidance -Inf",
               one(With(Start(), "guidance", F64(-std::numeric_limits<double>::infinity()))),
               O::kMalformed, "expected a finite number"});
  c.push_back({"guidance negative", one(With(Start(), "guidance", F32(-0.5f))), O::kMalformed,
               "motion_command.guidance: expected a guidance scale from 0 to 20, found -0.5"});
  c.push_back({"guidance just over the limit", one(With(Start(), "guidance", F32(20.01f))),
               O::kMalformed, "expected a guidance scale from 0 to 20, found 20.01"});
  c.push_back({"guidance huge", one(With(Start(), "guidance", F64(1e300))), O::kMalformed,
               "beyond the float32 range"});
  c.push_back({"guidance a string", one(With(Start(), "guidance", S("4"))), O::kMalformed,
               "motion_command.guidance: expected a number, found a string"});
  c.push_back({"guidance a bool", one(With(Start(), "guidance", Bool(false))), O::kMalformed,
               "expected a number, found false"});
  c.push_back(
      {"guidance at the limit", one(With(Start(), "guidance", F32(20.0f))), O::kAccepted, ""});
  c.push_back({"guidance 0", one(With(Start(), "guidance", F64(0.0))), O::kAccepted, ""});
  c.push_back({"guidance an integer", one(With(Start(), "guidance", U(4))), O::kAccepted, ""});

  // steps.
  c.push_back({"steps 0", one(With(Start(), "steps", U(0))), O::kMalformed,
               "motion_command.steps: expected 1 to 1000, found 0"});
  c.push_back({"steps 1001", one(With(Start(), "steps", U(1001))), O::kMalformed,
               "expected 1 to 1000, found 1001"});
  c.push_back({"steps 2^32+1", one(With(Start(), "steps", U((uint64_t{1} << 32) + 1))),
               O::kMalformed, "expected 1 to 1000, found 4294967297"});
  c.push_back({"steps negative", one(With(Start(), "steps", I(-5))), O::kMalformed,
               "motion_command.steps: expected a non-negative integer, found integer -5"});
  c.push_back({"steps a float", one(With(Start(), "steps", F32(2.5f))), O::kMalformed,
               "expected a non-negative integer, found number"});
  c.push_back({"steps beyond the model's", one(With(Start(), "steps", U(51))), O::kRefused,
               "sampling_steps 51 is not available: this model has 50 diffusion steps"});
  c.push_back({"steps 1", one(With(Start(), "steps", U(1))), O::kAccepted, ""});

  // sampler.
  c.push_back({"sampler empty", one(With(Start(), "sampler", S(""))), O::kMalformed,
               "motion_command.sampler: expected a sampler name, found an empty string"});
  c.push_back({"sampler too long", one(With(Start(), "sampler", S(std::string(33, 'd')))),
               O::kMalformed, "motion_command.sampler: expected at most 32 bytes, found 33"});
  c.push_back({"sampler unknown", one(With(Start(), "sampler", S("euler"))), O::kRefused,
               "unknown sampler 'euler'"});
  c.push_back({"sampler an integer", one(With(Start(), "sampler", U(1))), O::kMalformed,
               "motion_command.sampler: expected a string, found integer 1"});
  c.push_back({"sampler of invalid UTF-8", one(With(Start(), "sampler", S("dd\xffim"))),
               O::kMalformed, "motion_command.sampler: invalid UTF-8 at byte 2"});
  c.push_back({"sampler ddim", one(With(With(Start(), "sampler", S("ddim")), "steps", U(5))),
               O::kAccepted, ""});

  // max_duration.
  c.push_back({"max_duration 0", one(With(Start(), "max_duration", F32(0))), O::kMalformed,
               "motion_command.max_duration: expected seconds > 0 and at most 600, found 0"});
  c.push_back({"max_duration negative", one(With(Start(), "max_duration", F64(-1))), O::kMalformed,
               "found -1"});
  c.push_back({"max_duration NaN", one(With(Start(), "max_duration", F64(std::nan("")))),
               O::kMalformed, "motion_command.max_duration: expected a finite number"});
  c.push_back({"max_duration Inf",
               one(With(Start(), "max_duration", F32(std::numeric_limits<float>::infinity()))),
               O::kMalformed, "expected a finite number"});
  c.push_back({"max_duration over the limit", one(With(Start(), "max_duration", F32(600.5f))),
               O::kMalformed, "at most 600, found 600.5"});
  c.push_back({"max_duration below float32", one(With(Start(), "max_duration", F64(1e-50))),
               O::kMalformed, "expected seconds > 0"});
  c.push_back({"max_duration a string", one(With(Start(), "max_duration", S("5"))), O::kMalformed,
               "motion_command.max_duration: expected a number, found a string"});
  c.push_back({"max_duration at the limit", one(With(Start(), "max_duration", F32(600.0f))),
               O::kAccepted, ""});
  c.push_back(
      {"max_duration an integer", one(With(Start(), "max_duration", U(1))), O::kAccepted, ""});

  // The node's own refusals of valid commands.
  c.push_back({"append to no stream", one(With(Start("nobody"), "action", S("append"))),
               O::kRefused, "no such stream; start it first"});
  c.push_back({"stop no stream", one(With(Start("nobody"), "action", S("stop"))), O::kRefused,
               "no such stream"});
  return c;
}

// ---- the nodes --------------------------------------------------------------------------------

class CommandCorpusTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/kinema-corpus-XXXXXX";
    ASSERT_NE(mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // A small random model whose text encoder takes any prompt (the hashing encoder instead of
  // the random model's table of a few prompts).
  std::string WriteModel() {
    testing::ChildProcess writer({KINEMA_GENERATION_BIN, "--write-random-model", dir_ + "/model"});
    EXPECT_EQ(writer.Wait(120s), 0) << writer.stderr_text();
    const std::string path = dir_ + "/model/model.yaml";
    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    std::string yaml = text.str();
    const size_t kind = yaml.find("kind: table");
    EXPECT_NE(kind, std::string::npos) << yaml;
    if (kind != std::string::npos) yaml.replace(kind, 11, "kind: hashing");
    const size_t table = yaml.find("path: text_embeddings.json");
    EXPECT_NE(table, std::string::npos) << yaml;
    if (table != std::string::npos) yaml.replace(table, 26, "path: \"\"");
    std::ofstream(path, std::ios::trunc) << yaml;
    return path;
  }

  std::string dir_;
  zmq::context_t context_{1};
};

// One request on a fresh REQ socket; the reply, or nullopt when none came within `timeout`.
std::optional<std::string> Ask(zmq::context_t& context, const std::string& endpoint,
                               const std::vector<std::string>& frames,
                               std::chrono::milliseconds timeout) {
  zmq::socket_t req(context, zmq::socket_type::req);
  req.set(zmq::sockopt::linger, 0);
  req.connect(endpoint);
  for (size_t i = 0; i < frames.size(); ++i) {
    req.send(zmq::buffer(frames[i]),
             i + 1 < frames.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
  }
  zmq::pollitem_t item{req.handle(), 0, ZMQ_POLLIN, 0};
  if (zmq::poll(&item, 1, timeout) <= 0) return std::nullopt;
  zmq::message_t reply;
  if (!req.recv(reply, zmq::recv_flags::dontwait)) return std::nullopt;
  return reply.to_string();
}

// The newest status of `node` on `sub` that satisfies `done`, waiting up to `timeout`.
template <typename Done>
std::optional<msgs::NodeStatus> WaitForStatus(msgs::Subscriber& sub, const std::string& node,
                                              std::chrono::milliseconds timeout, Done done,
                                              testing::ChildProcess& process) {
  std::optional<msgs::NodeStatus> last;
  for (const auto deadline = Clock::now() + timeout; Clock::now() < deadline;) {
    process.Drain();  // the node's log must not fill its pipe
    const std::optional<msgs::ReceivedMessage> m = sub.Receive(50ms);
    if (!m || m->topic != msgs::StatusTopic(node)) continue;
    last = msgs::DecodeNodeStatus(m->body);
    if (done(*last)) return last;
  }
  return last;
}

uint64_t Extra(const msgs::NodeStatus& s, const std::string& name) {
  const auto it = s.counters.extra.find(name);
  return it == s.counters.extra.end() ? UINT64_MAX : it->second;
}

TEST_F(CommandCorpusTest, EveryCommandIsAnsweredAndEveryRejectionCounted) {
  const std::string model = WriteModel();
  const std::string cmd = "ipc://" + dir_ + "/generation.cmd";
  const std::string pub = "ipc://" + dir_ + "/generation.pub";
  testing::ChildProcess node(testing::GenerationNodeCommand(
      KINEMA_GENERATION_BIN, model, pub, cmd,
      {"--set", "generation.max_streams=64", "--set", "generation.on_motion_end=end"}));
  msgs::Subscriber status(context_, {{pub}, {msgs::StatusTopic("generation")}});
  ASSERT_TRUE(WaitForStatus(
      status, "generation", 120s, [](auto&) { return true; }, node))
      << "no status from the node: " << node.stderr_text();

  const std::vector<Case> corpus = Corpus();
  ASSERT_GE(corpus.size(), 100u);
  std::map<Outcome, uint64_t> expected;
  for (const Case& row : corpus) {
    ++expected[row.outcome];
    const std::optional<std::string> bytes = Ask(context_, cmd, row.frames, 30s);
    node.Drain();
    ASSERT_TRUE(bytes) << row.name << ": no reply; " << node.stderr_text();
    const msgs::CommandReply reply = msgs::DecodeCommandReply(*bytes);
    EXPECT_EQ(reply.accepted, row.outcome == Outcome::kAccepted)
        << row.name << ": " << reply.reason;
    EXPECT_NE(reply.reason.find(row.reason), std::string::npos)
        << row.name << ": the reason \"" << reply.reason << "\" lacks \"" << row.reason << "\"";
    EXPECT_EQ(reply.reason.rfind("malformed command: ", 0) == 0, row.outcome == Outcome::kMalformed)
        << row.name << ": " << reply.reason;
  }

  // Beyond the socket's own limit ZeroMQ drops the connection: no reply, nothing counted.
  EXPECT_FALSE(
      Ask(context_, cmd, {std::string(msgs::kMaxRequestFrameBytes + 1, 'x')}, 1000ms).has_value());

  // The node still starts a stream, and its status counts every request exactly.
  const std::optional<std::string> last = Ask(context_, cmd, {Cmd(Start("after"))}, 30s);
  ASSERT_TRUE(last) << node.stderr_text();
  EXPECT_TRUE(msgs::DecodeCommandReply(*last).accepted) << msgs::DecodeCommandReply(*last).reason;
  ++expected[Outcome::kAccepted];
  const uint64_t total = corpus.size() + 1;
  const uint64_t rejected = total - expected[Outcome::kAccepted];
  const std::optional<msgs::NodeStatus> s = WaitForStatus(
      status, "generation", 30s,
      [&](const msgs::NodeStatus& st) { return st.counters.received == total; }, node);
  ASSERT_TRUE(s) << node.stderr_text();
  EXPECT_EQ(s->counters.received, total);
  EXPECT_EQ(s->counters.decode_errors, expected[Outcome::kMalformed]);
  EXPECT_EQ(Extra(*s, "commands_rejected"), rejected);
  EXPECT_EQ(Extra(*s, "requests_oversized"), expected[Outcome::kOversized]);
  EXPECT_EQ(Extra(*s, "requests_malformed"), expected[Outcome::kFrames]);
  EXPECT_EQ(Extra(*s, "streams_started"), expected[Outcome::kAccepted]);
  ASSERT_TRUE(s->last_errors.count("request"));
  EXPECT_NE(s->last_errors.at("request").find("exceeds the limit"), std::string::npos)
      << s->last_errors.at("request");
  EXPECT_TRUE(node.running()) << node.stderr_text();
  node.Signal(SIGTERM);
  EXPECT_EQ(node.Wait(30s), 0) << node.stderr_text();
}

// ---- malformed frames into the retarget node ------------------------------------------------

// A valid smpl_frame of the rest pose (identity rotations, the rest offsets' positions).
Entries RestFrame(const std::string& stream, uint64_t seq, bool eos) {
  std::array<double, 3 * msgs::kSmplJointCount> pos{};
  for (int j = 0; j < msgs::kSmplJointCount; ++j) {
    const int parent = msgs::kSmplParents[j];
    for (int k = 0; k < 3; ++k) {
      pos[3 * j + k] =
          msgs::kSmplRestOffsets[j][k] + (parent < 0 ? (k == 1 ? 0.9 : 0.0) : pos[3 * parent + k]);
    }
  }
  std::vector<std::string> positions, rotations;
  for (double p : pos) positions.push_back(F32(static_cast<float>(p)));
  for (int j = 0; j < msgs::kSmplJointCount; ++j) {
    for (float q : {1.0f, 0.0f, 0.0f, 0.0f}) rotations.push_back(F32(q));
  }
  return {{S("type"), S("smpl_frame")},
          {S("v"), U(1)},
          {S("stream"), S(stream)},
          {S("seq"), U(seq)},
          {S("frame"), U(seq)},
          {S("segment"), U(0)},
          {S("t_mono"), I(1)},
          {S("t_wall"), I(1)},
          {S("fps"), F32(30)},
          {S("root_pos"), Array({positions[0], positions[1], positions[2]})},
          {S("root_rot"), Array({F32(1), F32(0), F32(0), F32(0)})},
          {S("rot"), Array(rotations)},
          {S("pos"), Array(positions)},
          {S("eos"), Bool(eos)}};
}

TEST_F(CommandCorpusTest, TheRetargetNodeCountsMalformedFramesAndGoesOn) {
  msgs::Publisher generation(context_, {"ipc://" + dir_ + "/generation.pub"});
  const std::string node_pub = "ipc://" + dir_ + "/retarget.pub";
  testing::ChildProcess node(
      {KINEMA_RETARGET_BIN, "--set", "node.input_endpoints=[" + generation.endpoint() + "]",
       "--set", "node.pub_endpoint=" + node_pub, "--set", "node.heartbeat_period_s=0.2", "run"});
  msgs::Subscriber sub(context_, {{node_pub}, {}});
  ASSERT_TRUE(generation.WaitForSubscribers(msgs::kSmplFrameTopic, 1, 60s)) << node.stderr_text();
  ASSERT_TRUE(WaitForStatus(
      sub, "retarget", 60s, [](auto&) { return true; }, node))
      << node.stderr_text();

  // Each a smpl_frame that must not decode.
  const Entries good = RestFrame("walk", 0, false);
  const std::vector<std::string> malformed = {
      "",
      "\xc1",
      Map(good).substr(0, 40),
      Map(good) + std::string(1, '\0'),
      Array({S("smpl_frame")}),
      Map(With(good, "type", S("robot_frame"))),
      Map(With(good, "v", U(2))),
      Map(Plus(good, S("seq"), U(1))),
      Map(Plus(good, U(7), U(1))),
      Map(With(good, "stream", S("w\xff"))),
      Map(With(good, "stream", S(std::string(65, 's')))),
      Map(With(good, "stream", S("a b"))),
      Map(With(good, "stream", S(""))),
      Map(With(good, "stream", S(".x"))),
      Map(Without(good, "stream")),
      Map(With(good, "pos", F32Array(65, 0.0f))),
      Map(With(good, "pos", F32Array(66, std::nanf("")))),
      Map(With(good, "rot", F32Array(88, 0.0f))),
      Map(With(good, "root_rot", Array({F32(2), F32(0), F32(0), F32(0)}))),
      Map(With(good, "fps", F32(0))),
      Map(With(good, "seq", I(-1))),
      Map(Without(good, "eos")),
      Map(With(good, "segment", U(uint64_t{1} << 33))),
      Map(With(good, "future", S("\xed\xa0\x80"))),
      std::string(1 << 20, '\xff'),
  };
  for (const std::string& body : malformed) {
    ASSERT_TRUE(generation.Publish(msgs::kSmplFrameTopic, body));
    generation.ProcessSubscriptions();
    node.Drain();
    std::this_thread::sleep_for(2ms);  // pacing, not synchronisation
  }
  // Then a valid stream of ten frames, which must still come out as robot frames.
  for (uint64_t k = 0; k < 10; ++k) {
    ASSERT_TRUE(generation.Publish(msgs::kSmplFrameTopic, Map(RestFrame("walk", k, k == 9))));
    generation.ProcessSubscriptions();
    std::this_thread::sleep_for(2ms);
  }
  size_t robot_frames = 0;
  bool eos = false;
  std::optional<msgs::NodeStatus> status;
  for (const auto deadline = Clock::now() + 30s;
       Clock::now() < deadline &&
       !(eos && status && status->counters.decode_errors >= malformed.size());) {
    node.Drain();
    generation.ProcessSubscriptions();
    const std::optional<msgs::ReceivedMessage> m = sub.Receive(50ms);
    if (!m) continue;
    if (m->topic == msgs::kRobotFrameTopic) {
      const msgs::RobotFrame f = msgs::DecodeRobotFrame(m->body);
      EXPECT_EQ(f.stream, "walk");
      ++robot_frames;
      eos = eos || f.end_of_stream;
    } else if (m->topic == msgs::StatusTopic("retarget")) {
      status = msgs::DecodeNodeStatus(m->body);
    }
  }
  ASSERT_TRUE(status) << node.stderr_text();
  EXPECT_EQ(status->counters.decode_errors, malformed.size()) << node.stderr_text();
  EXPECT_EQ(robot_frames, 10u) << node.stderr_text();
  EXPECT_TRUE(eos);
  EXPECT_TRUE(status->last_errors.count("decode"));
  EXPECT_TRUE(node.running()) << node.stderr_text();
  node.Signal(SIGTERM);
  EXPECT_EQ(node.Wait(30s), 0) << node.stderr_text();
}

}  // namespace
}  // namespace kinema
