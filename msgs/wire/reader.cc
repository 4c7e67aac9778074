#include "msgs/wire/reader.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "msgs/limits.h"
#include "msgs/text_rules.h"

namespace kinema::msgs::wire {
namespace {

constexpr size_t kMaxDepth = kMaxNestingDepth;
constexpr size_t kMaxKeySize = kMaxKeyBytes;

// Rejects declared sizes the input cannot hold: every array element or map entry takes at
// least one byte (two for a key/value pair), so their total is at most the input size.
class BudgetVisitor : public msgpack::null_visitor {
 public:
  explicit BudgetVisitor(size_t bytes) : budget_(bytes) {}
  bool start_array(uint32_t n) { return Spend(n) && Enter(); }
  bool end_array() { return Leave(); }
  bool start_map(uint32_t n) { return Spend(2ull * n) && Enter(); }
  bool end_map() { return Leave(); }
  void parse_error(size_t, size_t) { problem_ = "malformed msgpack"; }
  void insufficient_bytes(size_t, size_t) { problem_ = "truncated msgpack"; }
  const std::string& problem() const { return problem_; }

 private:
  bool Spend(uint64_t n) {
    if (n > budget_) {
      problem_ = "declared container size exceeds the message size";
      return false;
    }
    budget_ -= n;
    return true;
  }
  bool Enter() {
    if (++depth_ > kMaxDepth) {
      problem_ = "nesting deeper than " + std::to_string(kMaxDepth);
      return false;
    }
    return true;
  }
  bool Leave() {
    --depth_;
    return true;
  }
  uint64_t budget_;
  size_t depth_ = 0;
  std::string problem_;
};

// One step from a message's root to a value (a map key or an array index), for errors.
struct PathStep {
  const PathStep* parent;
  std::string_view key;  // a map key, or empty for an array element
  size_t index;          // the array index when `key` is empty
};

// "smpl_frame.options.x[2]": `what` and the steps to the value, keys made printable.
std::string PathText(const std::string& what, const PathStep* step) {
  if (step == nullptr) return what;
  const std::string parent = PathText(what, step->parent);
  if (step->key.empty()) return parent + "[" + std::to_string(step->index) + "]";
  return parent + "." + Printable(step->key);
}

// Every string (keys and values, at any depth) is valid UTF-8, every map key is a string and
// no map has a key twice. Throws DecodeError naming the value's path.
void CheckStringsAndKeys(const msgpack::object& o, const std::string& what, const PathStep* at) {
  if (o.type == msgpack::type::STR) {
    const std::string problem = Utf8Problem(std::string_view(o.via.str.ptr, o.via.str.size));
    if (!problem.empty()) throw DecodeError(PathText(what, at), problem);
  } else if (o.type == msgpack::type::ARRAY) {
    for (uint32_t i = 0; i < o.via.array.size; ++i) {
      const msgpack::object& e = o.via.array.ptr[i];
      if (e.type != msgpack::type::STR && e.type != msgpack::type::ARRAY &&
          e.type != msgpack::type::MAP) {
        continue;  // numbers: nothing to check (frames are mostly float arrays)
      }
      const PathStep step{at, {}, i};
      CheckStringsAndKeys(e, what, &step);
    }
  } else if (o.type == msgpack::type::MAP) {
    std::vector<std::string_view> keys;
    keys.reserve(o.via.map.size);
    for (uint32_t i = 0; i < o.via.map.size; ++i) {
      const msgpack::object& k = o.via.map.ptr[i].key;
      if (k.type != msgpack::type::STR) {
        throw DecodeError(PathText(what, at), "expected string keys, found the key " + Describe(k) +
                                                  " (entry " + std::to_string(i) + ")");
      }
      const std::string_view key(k.via.str.ptr, k.via.str.size);
      const std::string problem = Utf8Problem(key);
      if (!problem.empty()) {
        throw DecodeError(PathText(what, at), "the key \"" + Printable(key) + "\": " + problem);
      }
      keys.push_back(key);
      const PathStep step{at, key.empty() ? std::string_view("\"\"") : key, 0};
      CheckStringsAndKeys(o.via.map.ptr[i].val, what, &step);
    }
    std::sort(keys.begin(), keys.end());
    const auto twice = std::adjacent_find(keys.begin(), keys.end());
    if (twice != keys.end()) {
      throw DecodeError(PathText(what, at),
                        "duplicate key \"" + Printable(*twice) + "\": a map has each key once");
    }
  }
}

msgpack::object_handle ParseBounded(std::string_view bytes, const std::string& what) {
  if (bytes.empty()) throw DecodeError(what, "empty message");
  BudgetVisitor budget(bytes.size());
  size_t offset = 0;
  if (!msgpack::parse(bytes.data(), bytes.size(), offset, budget)) {
    throw DecodeError(what, budget.problem().empty() ? "malformed msgpack" : budget.problem());
  }
  if (offset != bytes.size()) {
    throw DecodeError(
        what, std::to_string(bytes.size() - offset) + " trailing bytes after the msgpack object");
  }
  msgpack::object_handle handle;
  try {
    handle = msgpack::unpack(bytes.data(), bytes.size());
  } catch (const std::exception& e) {
    throw DecodeError(what, std::string("malformed msgpack (") + e.what() + ")");
  }
  CheckStringsAndKeys(handle.get(), what, nullptr);
  return handle;
}

const msgpack::object* FindIn(const msgpack::object_map& map, std::string_view key) {
  for (uint32_t i = 0; i < map.size; ++i) {
    const msgpack::object& k = map.ptr[i].key;
    if (k.type == msgpack::type::STR && std::string_view(k.via.str.ptr, k.via.str.size) == key) {
      return &map.ptr[i].val;
    }
  }
  return nullptr;
}

bool IsNumber(const msgpack::object& o) {
  return o.type == msgpack::type::FLOAT32 || o.type == msgpack::type::FLOAT64 ||
         o.type == msgpack::type::POSITIVE_INTEGER || o.type == msgpack::type::NEGATIVE_INTEGER;
}

// float32 narrowing with a defined result: finite values beyond the float32 range become ±Inf.
float NarrowToFloat(double value) {
  constexpr double kFloatMax = std::numeric_limits<float>::max();
  if (value > kFloatMax) return std::numeric_limits<float>::infinity();
  if (value < -kFloatMax) return -std::numeric_limits<float>::infinity();
  return static_cast<float>(value);
}

double AsDouble(const msgpack::object& o) {
  switch (o.type) {
    case msgpack::type::POSITIVE_INTEGER:
      return static_cast<double>(o.via.u64);
    case msgpack::type::NEGATIVE_INTEGER:
      return static_cast<double>(o.via.i64);
    default:
      return o.via.f64;  // msgpack-cxx stores float32 widened into f64
  }
}

}  // namespace

std::string Printable(std::string_view text) {
  constexpr size_t kMax = 64;
  std::string out;
  for (size_t i = 0; i < text.size() && i < kMax; ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c >= 0x20 && c < 0x7f && c != '\\') {
      out.push_back(static_cast<char>(c));
    } else {
      char escaped[5];
      std::snprintf(escaped, sizeof(escaped), "\\x%02x", c);
      out += escaped;
    }
  }
  if (text.size() > kMax) out += "...";
  return out;
}

std::string Describe(const msgpack::object& o) {
  switch (o.type) {
    case msgpack::type::NIL:
      return "nil";
    case msgpack::type::BOOLEAN:
      return o.via.boolean ? "true" : "false";
    case msgpack::type::POSITIVE_INTEGER:
      return "integer " + std::to_string(o.via.u64);
    case msgpack::type::NEGATIVE_INTEGER:
      return "integer " + std::to_string(o.via.i64);
    case msgpack::type::FLOAT32:
    case msgpack::type::FLOAT64:
      return "number " + std::to_string(o.via.f64);
    case msgpack::type::STR:
      return "a string of " + std::to_string(o.via.str.size) + " bytes";
    case msgpack::type::BIN:
      return "binary of " + std::to_string(o.via.bin.size) + " bytes";
    case msgpack::type::ARRAY:
      return "an array of " + std::to_string(o.via.array.size);
    case msgpack::type::MAP:
      return "a map of " + std::to_string(o.via.map.size);
    case msgpack::type::EXT:
      return "an extension value";
  }
  return "an unknown value";
}

Envelope PeekEnvelope(std::string_view bytes) {
  const msgpack::object_handle handle = ParseBounded(bytes, "message");
  const msgpack::object& root = handle.get();
  if (root.type != msgpack::type::MAP) {
    throw DecodeError("message", "expected a map, found " + Describe(root));
  }
  Envelope envelope;
  const msgpack::object* type = FindIn(root.via.map, "type");
  if (type == nullptr || type->type != msgpack::type::STR || type->via.str.size > kMaxKeySize) {
    throw DecodeError("message.type", type == nullptr
                                          ? "missing required key"
                                          : "expected a short string, found " + Describe(*type));
  }
  envelope.type.assign(type->via.str.ptr, type->via.str.size);
  const msgpack::object* v = FindIn(root.via.map, "v");
  if (v == nullptr || v->type != msgpack::type::POSITIVE_INTEGER) {
    throw DecodeError("message.v", v == nullptr
                                       ? "missing required key"
                                       : "expected a version number, found " + Describe(*v));
  }
  envelope.version = v->via.u64;
  const msgpack::object* seq = FindIn(root.via.map, "seq");
  if (seq != nullptr && seq->type == msgpack::type::POSITIVE_INTEGER) envelope.seq = seq->via.u64;
  const msgpack::object* stream = FindIn(root.via.map, "stream");
  if (stream != nullptr && stream->type == msgpack::type::STR &&
      stream->via.str.size <= kMaxKeySize) {
    envelope.stream.assign(stream->via.str.ptr, stream->via.str.size);
  }
  const msgpack::object* incarnation = FindIn(root.via.map, "incarnation");
  if (incarnation != nullptr && incarnation->type == msgpack::type::POSITIVE_INTEGER) {
    envelope.incarnation = incarnation->via.u64;
  }
  const msgpack::object* frame = FindIn(root.via.map, "frame");
  if (frame != nullptr && frame->type == msgpack::type::POSITIVE_INTEGER) {
    envelope.frame = frame->via.u64;
  }
  const msgpack::object* eos = FindIn(root.via.map, "eos");
  envelope.end_of_stream =
      eos != nullptr && eos->type == msgpack::type::BOOLEAN && eos->via.boolean;
  return envelope;
}

Reader::Reader(std::string_view bytes, std::string_view type, uint64_t version)
    : type_(type), handle_(ParseBounded(bytes, std::string(type))) {
  const msgpack::object& root = handle_.get();
  if (root.type != msgpack::type::MAP) Fail("message", "expected a map, found " + Describe(root));
  fields_.reserve(root.via.map.size);
  for (uint32_t i = 0; i < root.via.map.size; ++i) {
    const msgpack::object& k = root.via.map.ptr[i].key;  // a string: ParseBounded checked
    fields_.emplace_back(std::string_view(k.via.str.ptr, k.via.str.size), &root.via.map.ptr[i].val);
  }
  const msgpack::object& tag = Require("type");
  if (tag.type != msgpack::type::STR ||
      std::string_view(tag.via.str.ptr, tag.via.str.size) != type) {
    Fail("type",
         "expected \"" + std::string(type) + "\", found " +
             (tag.type == msgpack::type::STR
                  ? "\"" + Printable(std::string_view(tag.via.str.ptr, tag.via.str.size)) + "\""
                  : Describe(tag)));
  }
  version_ = Uint("v");
  if (version_ == 0 || version_ > version) {
    Fail("v", "message is version " + std::to_string(version_) +
                  " but this software only supports versions 1 to " + std::to_string(version));
  }
}

void Reader::Fail(std::string_view key, const std::string& problem) const {
  // Keys can come from the untrusted message (map entries): made printable and bounded.
  throw DecodeError(type_ + "." + Printable(key), problem);
}

const msgpack::object* Reader::Find(std::string_view key) const {
  for (const auto& [k, v] : fields_) {
    if (k == key) return v->type == msgpack::type::NIL ? nullptr : v;
  }
  return nullptr;
}

const msgpack::object& Reader::Require(std::string_view key) const {
  const msgpack::object* o = Find(key);
  if (o == nullptr) Fail(key, "missing required key");
  return *o;
}

std::string Reader::ToString(const msgpack::object& o, std::string_view key,
                             size_t max_size) const {
  if (o.type != msgpack::type::STR) Fail(key, "expected a string, found " + Describe(o));
  if (o.via.str.size > max_size) {
    Fail(key, "expected at most " + std::to_string(max_size) + " bytes, found " +
                  std::to_string(o.via.str.size));
  }
  return std::string(o.via.str.ptr, o.via.str.size);
}

std::string Reader::String(std::string_view key, size_t max_size) const {
  return ToString(Require(key), key, max_size);
}

std::string Reader::StreamId(std::string_view key) const {
  std::string id = String(key, kMaxStreamIdBytes);
  const std::string problem = StreamIdProblem(id);
  if (!problem.empty()) Fail(key, problem);
  return id;
}

uint64_t Reader::ToUint(const msgpack::object& o, std::string_view key) const {
  if (o.type != msgpack::type::POSITIVE_INTEGER) {
    Fail(key, "expected a non-negative integer, found " + Describe(o));
  }
  return o.via.u64;
}

uint64_t Reader::Uint(std::string_view key) const { return ToUint(Require(key), key); }

int64_t Reader::Int(std::string_view key) const {
  const msgpack::object& o = Require(key);
  if (o.type == msgpack::type::NEGATIVE_INTEGER) return o.via.i64;
  if (o.type == msgpack::type::POSITIVE_INTEGER &&
      o.via.u64 <= static_cast<uint64_t>(std::numeric_limits<int64_t>::max())) {
    return static_cast<int64_t>(o.via.u64);
  }
  Fail(key, "expected a 64-bit integer, found " + Describe(o));
}

bool Reader::ToBool(const msgpack::object& o, std::string_view key) const {
  if (o.type != msgpack::type::BOOLEAN) Fail(key, "expected true or false, found " + Describe(o));
  return o.via.boolean;
}

bool Reader::Bool(std::string_view key) const { return ToBool(Require(key), key); }

double Reader::ToNumber(const msgpack::object& o, std::string_view key, bool finite) const {
  if (!IsNumber(o)) Fail(key, "expected a number, found " + Describe(o));
  const double value = AsDouble(o);
  if (finite && !std::isfinite(value)) Fail(key, "expected a finite number, found " + Describe(o));
  return value;
}

double Reader::Number(std::string_view key, bool finite) const {
  return ToNumber(Require(key), key, finite);
}

float Reader::ToFloat(const msgpack::object& o, std::string_view key, bool finite) const {
  const float value = NarrowToFloat(ToNumber(o, key, finite));
  if (finite && !std::isfinite(value)) {
    Fail(key, "expected a finite number, found " + Describe(o) + ", beyond the float32 range");
  }
  return value;
}

float Reader::Float(std::string_view key, bool finite) const {
  return ToFloat(Require(key), key, finite);
}

float Reader::ElementToFloat(const msgpack::object& e, std::string_view key, size_t index,
                             bool finite) const {
  // The element's position goes into the message only on failure: no string work per element.
  if (!IsNumber(e)) {
    Fail(key, "element " + std::to_string(index) + ": expected a number, found " + Describe(e));
  }
  const float value = NarrowToFloat(AsDouble(e));
  if (finite && !std::isfinite(value)) {
    Fail(key, "element " + std::to_string(index) + ": expected a finite number, found " +
                  Describe(e) + (std::isfinite(AsDouble(e)) ? ", beyond the float32 range" : ""));
  }
  return value;
}

void Reader::Floats(std::string_view key, float* out, size_t count, bool finite) const {
  const msgpack::object& o = Require(key);
  if (o.type != msgpack::type::ARRAY || o.via.array.size != count) {
    Fail(key, "expected an array of " + std::to_string(count) + " numbers, found " + Describe(o));
  }
  for (size_t i = 0; i < count; ++i) out[i] = ElementToFloat(o.via.array.ptr[i], key, i, finite);
}

std::vector<float> Reader::ToFloatVector(const msgpack::object& o, std::string_view key,
                                         size_t max_count, bool finite) const {
  if (o.type != msgpack::type::ARRAY || o.via.array.size > max_count) {
    Fail(key, "expected an array of at most " + std::to_string(max_count) + " numbers, found " +
                  Describe(o));
  }
  std::vector<float> values(o.via.array.size);
  for (size_t i = 0; i < values.size(); ++i) {
    values[i] = ElementToFloat(o.via.array.ptr[i], key, i, finite);
  }
  return values;
}

std::vector<float> Reader::FloatVector(std::string_view key, size_t max_count, bool finite) const {
  return ToFloatVector(Require(key), key, max_count, finite);
}

std::vector<std::string> Reader::StringVector(std::string_view key, size_t max_count,
                                              size_t max_size) const {
  const msgpack::object& o = Require(key);
  if (o.type != msgpack::type::ARRAY || o.via.array.size > max_count) {
    Fail(key, "expected an array of at most " + std::to_string(max_count) + " strings, found " +
                  Describe(o));
  }
  std::vector<std::string> values;
  values.reserve(o.via.array.size);
  for (uint32_t i = 0; i < o.via.array.size; ++i) {
    values.push_back(
        ToString(o.via.array.ptr[i], std::string(key) + "[" + std::to_string(i) + "]", max_size));
  }
  return values;
}

const msgpack::object_map& Reader::ToMap(const msgpack::object& o, std::string_view key,
                                         size_t max_count) const {
  if (o.type != msgpack::type::MAP || o.via.map.size > max_count) {
    Fail(key, "expected a map of at most " + std::to_string(max_count) + " entries, found " +
                  Describe(o));
  }
  return o.via.map;
}

std::map<std::string, uint64_t> Reader::UintMap(std::string_view key, size_t max_count) const {
  const msgpack::object_map& map = ToMap(Require(key), key, max_count);
  std::map<std::string, uint64_t> values;
  for (uint32_t i = 0; i < map.size; ++i) {
    std::string k = ToString(map.ptr[i].key, key, kMaxKeySize);
    values[k] = ToUint(map.ptr[i].val, std::string(key) + "." + k);
  }
  return values;
}

std::map<std::string, std::string> Reader::StringMap(std::string_view key, size_t max_count,
                                                     size_t max_size) const {
  const msgpack::object_map& map = ToMap(Require(key), key, max_count);
  std::map<std::string, std::string> values;
  for (uint32_t i = 0; i < map.size; ++i) {
    std::string k = ToString(map.ptr[i].key, key, kMaxKeySize);
    values[k] = ToString(map.ptr[i].val, std::string(key) + "." + k, max_size);
  }
  return values;
}

std::map<std::string, double> Reader::DoubleMap(std::string_view key, size_t max_count) const {
  const msgpack::object_map& map = ToMap(Require(key), key, max_count);
  std::map<std::string, double> values;
  for (uint32_t i = 0; i < map.size; ++i) {
    std::string k = ToString(map.ptr[i].key, key, kMaxKeySize);
    // Metrics may legitimately be NaN (e.g. "no contact frames"): not rejected here.
    values[k] = ToNumber(map.ptr[i].val, std::string(key) + "." + k, /*finite=*/false);
  }
  return values;
}

std::map<std::string, bool> Reader::BoolMap(std::string_view key, size_t max_count) const {
  const msgpack::object_map& map = ToMap(Require(key), key, max_count);
  std::map<std::string, bool> values;
  for (uint32_t i = 0; i < map.size; ++i) {
    std::string k = ToString(map.ptr[i].key, key, kMaxKeySize);
    values[k] = ToBool(map.ptr[i].val, std::string(key) + "." + k);
  }
  return values;
}

std::string Reader::RawValue(const msgpack::object& o) const {
  msgpack::sbuffer buffer;
  msgpack::pack(buffer, o);
  return std::string(buffer.data(), buffer.size());
}

}  // namespace kinema::msgs::wire
