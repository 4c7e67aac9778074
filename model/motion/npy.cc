#include "model/motion/npy.h"

#include <cctype>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

namespace kinema::model {
namespace {

constexpr char kMagic[] = "\x93NUMPY";
constexpr size_t kMagicSize = 6;
constexpr size_t kMaxHeaderSize = 65536;  // real headers are ~100 bytes; bounds allocation

struct DtypeInfo {
  NpyDtype dtype;
  const char* descr;
  int size;
};
constexpr DtypeInfo kDtypes[] = {
    {NpyDtype::kFloat32, "<f4", 4}, {NpyDtype::kFloat64, "<f8", 8}, {NpyDtype::kInt8, "|i1", 1},
    {NpyDtype::kInt16, "<i2", 2},   {NpyDtype::kInt32, "<i4", 4},   {NpyDtype::kInt64, "<i8", 8},
    {NpyDtype::kUint8, "|u1", 1},   {NpyDtype::kUint16, "<u2", 2},  {NpyDtype::kUint32, "<u4", 4},
    {NpyDtype::kUint64, "<u8", 8},  {NpyDtype::kBool, "|b1", 1},
};

const DtypeInfo& Info(NpyDtype dtype) {
  for (const DtypeInfo& info : kDtypes) {
    if (info.dtype == dtype) return info;
  }
  throw NpyError("unknown NpyDtype");
}

// The header is a Python dict literal, e.g.
//   {'descr': '<f8', 'fortran_order': False, 'shape': (1287, 272), }
// This parser accepts exactly the literals numpy writes there: strings, True/False and tuples
// of non-negative integers.
class HeaderParser {
 public:
  HeaderParser(std::string_view text, const std::string& source) : text_(text), source_(source) {}

  struct Header {
    std::string descr;
    bool fortran_order = false;
    std::vector<int64_t> shape;
  };

  Header Parse() {
    Header header;
    bool have_descr = false, have_order = false, have_shape = false;
    Expect('{');
    while (true) {
      SkipSpace();
      if (Peek() == '}') break;
      const std::string key = ParseString();
      Expect(':');
      SkipSpace();
      if (key == "descr") {
        header.descr = ParseString();
        have_descr = true;
      } else if (key == "fortran_order") {
        header.fortran_order = ParseBool();
        have_order = true;
      } else if (key == "shape") {
        header.shape = ParseShape();
        have_shape = true;
      } else {
        Fail("unexpected header key '" + key + "'");
      }
      SkipSpace();
      if (Peek() == ',') ++pos_;
    }
    if (!have_descr || !have_order || !have_shape) {
      Fail("header lacks one of 'descr', 'fortran_order', 'shape'");
    }
    return header;
  }

 private:
  [[noreturn]] void Fail(const std::string& what) const {
    throw NpyError(source_ + ": bad .npy header at byte " + std::to_string(pos_) + ": " + what +
                   " (header: " + std::string(text_) + ")");
  }
  char Peek() const { return pos_ < text_.size() ? text_[pos_] : '\0'; }
  void SkipSpace() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
  }
  void Expect(char c) {
    SkipSpace();
    if (Peek() != c) Fail(std::string("expected '") + c + "'");
    ++pos_;
  }
  std::string ParseString() {
    SkipSpace();
    const char quote = Peek();
    if (quote != '\'' && quote != '"') Fail("expected a quoted string");
    const size_t end = text_.find(quote, pos_ + 1);
    if (end == std::string_view::npos) Fail("unterminated string");
    std::string value(text_.substr(pos_ + 1, end - pos_ - 1));
    pos_ = end + 1;
    return value;
  }
  bool ParseBool() {
    if (text_.substr(pos_, 4) == "True") {
      pos_ += 4;
      return true;
    }
    if (text_.substr(pos_, 5) == "False") {
      pos_ += 5;
      return false;
    }
    Fail("expected True or False");
  }
  std::vector<int64_t> ParseShape() {
    std::vector<int64_t> shape;
    Expect('(');
    while (true) {
      SkipSpace();
      if (Peek() == ')') break;
      if (!std::isdigit(static_cast<unsigned char>(Peek()))) Fail("expected a dimension");
      int64_t dim = 0;
      while (std::isdigit(static_cast<unsigned char>(Peek()))) {
        if (dim > (std::numeric_limits<int64_t>::max() - 9) / 10) Fail("dimension overflows");
        dim = dim * 10 + (text_[pos_++] - '0');
      }
      if (shape.size() >= 32) Fail("more than 32 dimensions");
      shape.push_back(dim);
      SkipSpace();
      if (Peek() == ',') ++pos_;
    }
    ++pos_;
    return shape;
  }

  std::string_view text_;
  const std::string& source_;
  size_t pos_ = 0;
};

uint32_t ReadLittleEndian(const unsigned char* p, int bytes) {
  uint32_t value = 0;
  for (int i = bytes - 1; i >= 0; --i) value = (value << 8) | p[i];
  return value;
}

template <typename T>
T Load(const uint8_t* p) {
  T value;
  std::memcpy(&value, p, sizeof(T));
  return value;
}

std::string ShapeText(const std::vector<int64_t>& shape) {
  std::ostringstream out;
  out << "(";
  for (size_t i = 0; i < shape.size(); ++i)
    out << shape[i] << (shape.size() == 1 ? "," : i + 1 < shape.size() ? ", " : "");
  out << ")";
  return out.str();
}

int64_t CountElements(const std::vector<int64_t>& shape, const std::string& source) {
  int64_t count = 1;
  for (int64_t dim : shape) {
    if (dim < 0 || (dim != 0 && count > std::numeric_limits<int64_t>::max() / dim)) {
      throw NpyError(source + ": shape " + ShapeText(shape) + " overflows");
    }
    count *= dim;
  }
  return count;
}

}  // namespace

const char* NpyDescr(NpyDtype dtype) { return Info(dtype).descr; }
int NpyItemSize(NpyDtype dtype) { return Info(dtype).size; }

int64_t NpyArray::element_count() const { return CountElements(shape, "NpyArray"); }

std::vector<double> NpyArray::ToDoubles() const {
  const int64_t n = element_count();
  const int size = NpyItemSize(dtype);
  std::vector<double> out(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) {
    const uint8_t* p = bytes.data() + i * size;
    switch (dtype) {
      case NpyDtype::kFloat32:
        out[i] = Load<float>(p);
        break;
      case NpyDtype::kFloat64:
        out[i] = Load<double>(p);
        break;
      case NpyDtype::kInt8:
        out[i] = Load<int8_t>(p);
        break;
      case NpyDtype::kInt16:
        out[i] = Load<int16_t>(p);
        break;
      case NpyDtype::kInt32:
        out[i] = Load<int32_t>(p);
        break;
      case NpyDtype::kInt64:
        out[i] = static_cast<double>(Load<int64_t>(p));
        break;
      case NpyDtype::kUint8:
        out[i] = Load<uint8_t>(p);
        break;
      case NpyDtype::kUint16:
        out[i] = Load<uint16_t>(p);
        break;
      case NpyDtype::kUint32:
        out[i] = Load<uint32_t>(p);
        break;
      case NpyDtype::kUint64:
        out[i] = static_cast<double>(Load<uint64_t>(p));
        break;
      case NpyDtype::kBool:
        out[i] = p[0] != 0 ? 1.0 : 0.0;
        break;
    }
  }
  return out;
}

std::vector<float> NpyArray::ToFloats() const {
  if (dtype == NpyDtype::kFloat32) {
    std::vector<float> out(static_cast<size_t>(element_count()));
    std::memcpy(out.data(), bytes.data(), out.size() * sizeof(float));
    return out;
  }
  const std::vector<double> wide = ToDoubles();
  return std::vector<float>(wide.begin(), wide.end());
}

NpyArray ParseNpy(std::string_view bytes, const std::string& source) {
  if (bytes.size() < kMagicSize + 2 || std::memcmp(bytes.data(), kMagic, kMagicSize) != 0) {
    throw NpyError(source + ": not a .npy file (missing the \\x93NUMPY magic)");
  }
  const auto* raw = reinterpret_cast<const unsigned char*>(bytes.data());
  const int major = raw[6];
  if (major < 1 || major > 3) {
    throw NpyError(source + ": .npy format version " + std::to_string(major) + "." +
                   std::to_string(raw[7]) + " is not supported (only 1.x, 2.x, 3.x)");
  }
  const int length_bytes = major == 1 ? 2 : 4;
  const size_t prefix = kMagicSize + 2 + length_bytes;
  if (bytes.size() < prefix) throw NpyError(source + ": truncated .npy header");
  const uint32_t header_size = ReadLittleEndian(raw + kMagicSize + 2, length_bytes);
  if (header_size > kMaxHeaderSize) {
    throw NpyError(source + ": .npy header of " + std::to_string(header_size) +
                   " bytes is implausibly large (limit " + std::to_string(kMaxHeaderSize) + ")");
  }
  if (bytes.size() < prefix + header_size) throw NpyError(source + ": truncated .npy header");

  const HeaderParser::Header header =
      HeaderParser(bytes.substr(prefix, header_size), source).Parse();
  NpyArray array;
  bool known = false;
  std::string descr = header.descr;
  if (descr.size() == 3 && descr[0] == '=') descr[0] = '<';  // native order on x86 is little
  for (const DtypeInfo& info : kDtypes) {
    if (descr == info.descr || (info.size == 1 && descr.substr(1) == info.descr + 1)) {
      array.dtype = info.dtype;
      known = true;
    }
  }
  if (!known) {
    throw NpyError(source + ": dtype '" + header.descr +
                   "' is not supported (expected little-endian float32/64, int, uint or bool)");
  }
  if (header.fortran_order) {
    throw NpyError(source + ": Fortran-ordered arrays are not supported (save with C order)");
  }
  array.shape = header.shape;
  const int64_t count = CountElements(array.shape, source);
  const size_t data_offset = prefix + header_size;
  const uint64_t available = bytes.size() - data_offset;
  const int item = NpyItemSize(array.dtype);
  if (static_cast<uint64_t>(count) > available / item ||
      static_cast<uint64_t>(count) * item != available) {
    throw NpyError(source + ": data size " + std::to_string(available) +
                   " bytes does not match shape " + ShapeText(array.shape) + " of " + header.descr +
                   " (" + std::to_string(static_cast<uint64_t>(count) * item) + " bytes expected)");
  }
  array.bytes.assign(raw + data_offset, raw + bytes.size());
  return array;
}

NpyArray ReadNpy(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw NpyError(path + ": cannot open for reading");
  std::ostringstream contents;
  contents << in.rdbuf();
  return ParseNpy(contents.str(), path);
}

std::string SerializeNpy(const NpyArray& array) {
  const int64_t count = CountElements(array.shape, "SerializeNpy");
  if (static_cast<uint64_t>(count) * NpyItemSize(array.dtype) != array.bytes.size()) {
    throw NpyError("SerializeNpy: " + std::to_string(array.bytes.size()) +
                   " bytes do not match shape " + ShapeText(array.shape));
  }
  std::string dict = std::string("{'descr': '") + NpyDescr(array.dtype) +
                     "', 'fortran_order': False, 'shape': " + ShapeText(array.shape) + ", }";
  // Pad with spaces so the data starts on a 64-byte boundary; the header ends with '\n'.
  const bool version2 = dict.size() + 1 + kMagicSize + 4 > 65535;
  const size_t prefix = kMagicSize + 2 + (version2 ? 4 : 2);
  const size_t total = (prefix + dict.size() + 1 + 63) / 64 * 64;
  dict.append(total - prefix - dict.size() - 1, ' ');
  dict.push_back('\n');
  std::string out(kMagic, kMagicSize);
  out.push_back(static_cast<char>(version2 ? 2 : 1));
  out.push_back(0);
  const uint32_t size = static_cast<uint32_t>(dict.size());
  for (int i = 0; i < (version2 ? 4 : 2); ++i)
    out.push_back(static_cast<char>((size >> (8 * i)) & 0xff));
  out += dict;
  out.append(reinterpret_cast<const char*>(array.bytes.data()), array.bytes.size());
  return out;
}

namespace {

template <typename T>
void WriteTyped(const std::string& path, const std::vector<int64_t>& shape,
                const std::vector<T>& data, NpyDtype dtype) {
  NpyArray array;
  array.shape = shape;
  array.dtype = dtype;
  if (CountElements(shape, path) != static_cast<int64_t>(data.size())) {
    throw NpyError(path + ": shape " + ShapeText(shape) + " does not hold " +
                   std::to_string(data.size()) + " elements");
  }
  array.bytes.resize(data.size() * sizeof(T));
  std::memcpy(array.bytes.data(), data.data(), array.bytes.size());
  const std::string bytes = SerializeNpy(array);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw NpyError(path + ": cannot write");
}

}  // namespace

void WriteNpy(const std::string& path, const std::vector<int64_t>& shape,
              const std::vector<float>& data) {
  WriteTyped(path, shape, data, NpyDtype::kFloat32);
}

void WriteNpy(const std::string& path, const std::vector<int64_t>& shape,
              const std::vector<double>& data) {
  WriteTyped(path, shape, data, NpyDtype::kFloat64);
}

}  // namespace kinema::model
