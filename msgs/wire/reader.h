// Internal: total, bounds-checked reading of one message (a msgpack map with string keys).
//
// Only msgs/*.cc use this. Every accessor throws DecodeError naming "<type>.<key>" and the
// expected versus found value; nothing else escapes. Every string of a message (keys and values,
// at any depth) must be valid UTF-8, every map key a string, and no map may hold a key twice:
// the parse rejects the message otherwise, naming the key. Before msgpack-cxx builds its object
// tree (which allocates per declared element), a pass with a counting visitor rejects inputs whose
// declared array and map sizes exceed what the bytes could hold, so a tiny message cannot make
// the decoder allocate without bound.
#pragma once

#include <cstdint>
#include <map>
#include <msgpack.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "msgs/decode_error.h"

namespace kinema::msgs::wire {

// The envelope every message carries, plus the common fields tools look at.
struct Envelope {
  std::string type;               // "type" tag, e.g. "smpl_frame"
  uint64_t version = 0;           // "v", the schema's major version
  std::optional<uint64_t> seq;    // "seq" when present and a non-negative integer
  std::string stream;             // "stream" when present and a string, else ""
  uint64_t incarnation = 0;       // "incarnation" when present and a non-negative integer
  std::optional<uint64_t> frame;  // "frame" when present and a non-negative integer
  bool end_of_stream = false;     // "eos" when present and true
};

// Reads only the envelope of any message (for tools). Throws DecodeError.
Envelope PeekEnvelope(std::string_view bytes);

class Reader {
 public:
  // Parses `bytes` and checks the envelope: "type" must be `type` and "v" in [1, `version`]
  // (a newer version is rejected naming both). Throws DecodeError.
  Reader(std::string_view bytes, std::string_view type, uint64_t version);

  uint64_t version() const { return version_; }  // the version the sender wrote

  // nullptr when `key` is absent (or nil): for optional fields. Unknown keys are ignored.
  const msgpack::object* Find(std::string_view key) const;
  // Throws DecodeError "missing required key" when absent.
  const msgpack::object& Require(std::string_view key) const;

  // Conversions; `key` only names the field in errors.
  std::string String(std::string_view key, size_t max_size) const;
  std::string ToString(const msgpack::object& o, std::string_view key, size_t max_size) const;
  // The stream id at `key`, checked against the stream id rules (msgs/text_rules.h).
  std::string StreamId(std::string_view key) const;
  uint64_t Uint(std::string_view key) const;
  uint64_t ToUint(const msgpack::object& o, std::string_view key) const;
  int64_t Int(std::string_view key) const;
  bool Bool(std::string_view key) const;
  bool ToBool(const msgpack::object& o, std::string_view key) const;
  // Any msgpack number (float32, float64, integer). `finite` rejects NaN and ±Inf.
  double Number(std::string_view key, bool finite) const;
  double ToNumber(const msgpack::object& o, std::string_view key, bool finite) const;
  // A number for a float32 field. A finite float64 beyond the float32 range (|x| > 3.4e38)
  // narrows to ±Inf, so `finite` rejects it too (a plain cast would be undefined behaviour and
  // would let an infinite value through the check).
  float Float(std::string_view key, bool finite) const;
  float ToFloat(const msgpack::object& o, std::string_view key, bool finite) const;
  // An array of exactly `count` numbers into out[0..count), narrowed to float32 like Float.
  void Floats(std::string_view key, float* out, size_t count, bool finite) const;
  // An array of at most `max_count` numbers, narrowed to float32 like Float.
  std::vector<float> FloatVector(std::string_view key, size_t max_count, bool finite) const;
  std::vector<float> ToFloatVector(const msgpack::object& o, std::string_view key, size_t max_count,
                                   bool finite) const;
  std::vector<std::string> StringVector(std::string_view key, size_t max_count,
                                        size_t max_size) const;
  // Maps with string keys (at most `max_count` entries, keys at most 256 bytes).
  std::map<std::string, uint64_t> UintMap(std::string_view key, size_t max_count) const;
  std::map<std::string, std::string> StringMap(std::string_view key, size_t max_count,
                                               size_t max_size) const;
  std::map<std::string, double> DoubleMap(std::string_view key, size_t max_count) const;
  std::map<std::string, bool> BoolMap(std::string_view key, size_t max_count) const;

  // The msgpack encoding of the value at `key` (e.g. to pass a forward-compatible map through).
  std::string RawValue(const msgpack::object& o) const;

  [[noreturn]] void Fail(std::string_view key, const std::string& problem) const;

 private:
  float ElementToFloat(const msgpack::object& e, std::string_view key, size_t index,
                       bool finite) const;
  const msgpack::object_map& ToMap(const msgpack::object& o, std::string_view key,
                                   size_t max_count) const;

  std::string type_;
  uint64_t version_ = 0;
  msgpack::object_handle handle_;
  std::vector<std::pair<std::string_view, const msgpack::object*>> fields_;
};

// `text` (untrusted bytes) safe for an error message: non-printable bytes and backslashes as
// \xNN, at most 64 characters, then "...".
std::string Printable(std::string_view text);

// What a msgpack object is, for error messages: "a string of 5 bytes", "an array of 65", ...
std::string Describe(const msgpack::object& o);

}  // namespace kinema::msgs::wire
