// The safetensors format: ReadSafetensors, WriteSafetensors.
#include "model/checkpoint/safetensors.h"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>

namespace kinema::model {
namespace {

constexpr uint64_t kMaxHeaderBytes = uint64_t{100} << 20;
constexpr size_t kAlignment = 64;

const std::pair<const char*, DType> kDTypes[] = {
    {"F32", DType::kFloat32},   {"F64", DType::kFloat64}, {"F16", DType::kFloat16},
    {"BF16", DType::kBFloat16}, {"I64", DType::kInt64},   {"I32", DType::kInt32},
    {"I16", DType::kInt16},     {"I8", DType::kInt8},     {"U8", DType::kUint8},
    {"BOOL", DType::kBool},
};

const char* SafetensorsName(DType dtype) {
  for (const auto& [name, type] : kDTypes) {
    if (type == dtype) return name;
  }
  return "?";
}

// The JSON header of the safetensors file `in` (`size` bytes, read from its start), and in
// `data_start` where the tensor data begins.
nlohmann::json ReadHeader(std::ifstream& in, const std::string& path, uint64_t size,
                          uint64_t* data_start) {
  if (size < 8)
    throw WeightsError(path + ": " + std::to_string(size) + " bytes: too short for safetensors");
  unsigned char length[8];
  in.read(reinterpret_cast<char*>(length), 8);
  uint64_t header_size = 0;
  for (int i = 7; i >= 0; --i) header_size = (header_size << 8) | length[i];
  if (header_size > kMaxHeaderBytes || header_size > size - 8) {
    throw WeightsError(path + ": safetensors header of " + std::to_string(header_size) +
                       " bytes does not fit in a file of " + std::to_string(size) +
                       " bytes (truncated or not safetensors?)");
  }
  std::string text(header_size, '\0');
  if (!in.read(text.data(), static_cast<std::streamsize>(header_size))) {
    throw WeightsError(path + ": reading the safetensors header failed");
  }
  nlohmann::json header;
  try {
    header = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw WeightsError(path + ": the safetensors header is not valid JSON: " + e.what());
  }
  if (!header.is_object())
    throw WeightsError(path + ": the safetensors header is not a JSON object");
  *data_start = 8 + header_size;
  return header;
}

// The string values of the header's "__metadata__" object into `metadata` (if given).
void ReadMetadata(const nlohmann::json& entry, std::map<std::string, std::string>* metadata) {
  if (!metadata || !entry.is_object()) return;
  for (const auto& [key, value] : entry.items()) {
    if (value.is_string()) (*metadata)[key] = value.get<std::string>();
  }
}

// A tensor's header entry, checked ("where" names the file and the tensor in errors).
struct TensorEntry {
  DType dtype;
  std::vector<int64_t> shape;
  uint64_t begin, end;  // byte range in the data part
};

TensorEntry ParseTensorEntry(const nlohmann::json& entry, const std::string& where,
                             uint64_t data_size) {
  if (!entry.is_object() || !entry.contains("dtype") || !entry.contains("shape") ||
      !entry.contains("data_offsets") || !entry["dtype"].is_string() ||
      !entry["shape"].is_array() || !entry["data_offsets"].is_array() ||
      entry["data_offsets"].size() != 2) {
    throw WeightsError(where + ": malformed header entry " + entry.dump());
  }
  const std::string dtype_name = entry["dtype"].get<std::string>();
  const auto type = std::find_if(std::begin(kDTypes), std::end(kDTypes),
                                 [&](const auto& t) { return dtype_name == t.first; });
  if (type == std::end(kDTypes))
    throw WeightsError(where + ": unsupported dtype '" + dtype_name + "'");
  std::vector<int64_t> shape;
  for (const auto& dim : entry["shape"]) {
    if (!dim.is_number_unsigned())
      throw WeightsError(where + ": bad shape " + entry["shape"].dump());
    shape.push_back(dim.get<int64_t>());
  }
  const auto& offsets = entry["data_offsets"];
  if (!offsets[0].is_number_unsigned() || !offsets[1].is_number_unsigned()) {
    throw WeightsError(where + ": bad data_offsets " + offsets.dump());
  }
  const uint64_t begin = offsets[0].get<uint64_t>();
  const uint64_t end = offsets[1].get<uint64_t>();
  if (begin > end || end > data_size) {
    throw WeightsError(where + ": data_offsets [" + std::to_string(begin) + ", " +
                       std::to_string(end) + "] lie outside the " + std::to_string(data_size) +
                       " data bytes (truncated file?)");
  }
  return {type->second, std::move(shape), begin, end};
}

// Reads the tensor `t` of the data part at `data_start` of `in`.
TensorData ReadTensor(std::ifstream& in, const TensorEntry& t, uint64_t data_start,
                      const std::string& where) {
  // Each tensor gets its own buffer, so that the model can release what it has converted; the
  // buffer is not cleared first (the read fills it).
  const size_t size = t.end - t.begin;
  std::shared_ptr<uint8_t> bytes = AllocateTensorBytes(std::max<size_t>(size, 1));
  in.seekg(static_cast<std::streamoff>(data_start + t.begin));
  if (!in.read(reinterpret_cast<char*>(bytes.get()), static_cast<std::streamsize>(size))) {
    throw WeightsError(where + ": read failed");
  }
  try {
    const uint8_t* data = bytes.get();
    return TensorData(t.dtype, t.shape, std::move(bytes), data, size);
  } catch (const WeightsError& e) {
    throw WeightsError(where + ": " + e.what());
  }
}

}  // namespace

struct SafetensorsFile::Entry {
  TensorEntry tensor;
};

SafetensorsFile::SafetensorsFile(std::string path) : path_(std::move(path)) {
  std::ifstream in(path_, std::ios::binary | std::ios::ate);
  if (!in) throw WeightsError(path_ + ": cannot open for reading");
  const uint64_t size = static_cast<uint64_t>(in.tellg());
  in.seekg(0);
  const nlohmann::json header = ReadHeader(in, path_, size, &data_start_);
  for (const auto& [name, entry] : header.items()) {
    if (name == "__metadata__") {
      ReadMetadata(entry, &metadata_);
      continue;
    }
    const std::string where = path_ + ": tensor '" + name + "'";
    entries_.emplace(name, Entry{ParseTensorEntry(entry, where, size - data_start_)});
  }
}

SafetensorsFile::~SafetensorsFile() = default;

TensorShapes SafetensorsFile::shapes() const {
  TensorShapes shapes;
  for (const auto& [name, entry] : entries_) shapes.emplace(name, entry.tensor.shape);
  return shapes;
}

const SafetensorsFile::Entry& SafetensorsFile::Find(const std::string& name) const {
  const auto it = entries_.find(name);
  if (it == entries_.end()) throw WeightsError(path_ + ": no tensor '" + name + "'");
  return it->second;
}

DType SafetensorsFile::dtype(const std::string& name) const { return Find(name).tensor.dtype; }

TensorData SafetensorsFile::Read(const std::string& name) const {
  const Entry& entry = Find(name);
  std::ifstream in(path_, std::ios::binary);
  if (!in) throw WeightsError(path_ + ": cannot open for reading");
  return ReadTensor(in, entry.tensor, data_start_, path_ + ": tensor '" + name + "'");
}

StateDict ReadSafetensors(const std::string& path, std::map<std::string, std::string>* metadata) {
  const SafetensorsFile file(path);
  StateDict out;
  for (const auto& [name, shape] : file.shapes()) out.emplace(name, file.Read(name));
  if (metadata) *metadata = file.metadata();
  return out;
}

void WriteSafetensors(const std::string& path, const std::vector<TensorSpec>& specs,
                      const std::function<TensorData(const TensorSpec&)>& make,
                      const std::map<std::string, std::string>& metadata) {
  std::vector<const TensorSpec*> order;
  for (const TensorSpec& spec : specs) order.push_back(&spec);
  std::stable_sort(order.begin(), order.end(), [](const TensorSpec* a, const TensorSpec* b) {
    const int size_a = DTypeSize(a->dtype);
    const int size_b = DTypeSize(b->dtype);
    return size_a != size_b ? size_a > size_b : a->name < b->name;
  });
  nlohmann::ordered_json header = nlohmann::ordered_json::object();
  if (!metadata.empty()) header["__metadata__"] = metadata;
  uint64_t offset = 0;
  for (const TensorSpec* spec : order) {
    uint64_t bytes = static_cast<uint64_t>(DTypeSize(spec->dtype));
    for (int64_t dim : spec->shape) bytes *= static_cast<uint64_t>(dim);
    header[spec->name] = {{"dtype", SafetensorsName(spec->dtype)},
                          {"shape", spec->shape},
                          {"data_offsets", {offset, offset + bytes}}};
    offset += bytes;
  }
  std::string text = header.dump();
  text.append((kAlignment - (8 + text.size()) % kAlignment) % kAlignment, ' ');
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw WeightsError(path + ": cannot open for writing");
  char length[8];
  for (int i = 0; i < 8; ++i)
    length[i] = static_cast<char>((uint64_t{text.size()} >> (8 * i)) & 0xff);
  out.write(length, 8);
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  for (const TensorSpec* spec : order) {
    const TensorData tensor = make(*spec);
    if (tensor.dtype() != spec->dtype || tensor.shape() != spec->shape) {
      throw WeightsError(path + ": tensor '" + spec->name + "' was made as " +
                         DTypeName(tensor.dtype()) + " " + ShapeString(tensor.shape()) +
                         ", declared " + DTypeName(spec->dtype) + " " + ShapeString(spec->shape));
    }
    out.write(reinterpret_cast<const char*>(tensor.data()),
              static_cast<std::streamsize>(tensor.nbytes()));
  }
  if (!out.flush()) throw WeightsError(path + ": write failed");
}

void WriteSafetensors(const std::string& path, const StateDict& tensors,
                      const std::map<std::string, std::string>& metadata) {
  std::vector<TensorSpec> specs;
  for (const auto& [name, tensor] : tensors)
    specs.push_back({name, tensor.dtype(), tensor.shape()});
  WriteSafetensors(
      path, specs, [&](const TensorSpec& spec) { return tensors.at(spec.name); }, metadata);
}

}  // namespace kinema::model
