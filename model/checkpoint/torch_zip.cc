// torch.save's zip container: reading (ReadTorchCheckpoint) and writing (WriteTorchCheckpoint).
#include "model/checkpoint/torch_zip.h"

#include <zip.h>

#include <cstring>
#include <filesystem>
#include <memory>
#include <set>
#include <utility>

#include "model/checkpoint/pickle.h"
#include "model/checkpoint/weights.h"

namespace kinema::model {
namespace {

using pickle::Kind;
using pickle::Pickle;
using pickle::Value;

constexpr uint64_t kMaxPickleBytes = uint64_t{256} << 20;  // real data.pkl files are ~100 kB

struct ZipDiscard {
  void operator()(zip_t* zip) const { zip_discard(zip); }
};
using ZipHandle = std::unique_ptr<zip_t, ZipDiscard>;

struct ZipFileClose {
  void operator()(zip_file_t* file) const { zip_fclose(file); }
};

std::string ZipOpenError(int code) {
  zip_error_t error;
  zip_error_init_with_code(&error, code);
  std::string text = zip_error_strerror(&error);
  zip_error_fini(&error);
  return text;
}

// torch's storage class names of the element types.
const std::pair<const char*, DType> kStorageTypes[] = {
    {"FloatStorage", DType::kFloat32}, {"DoubleStorage", DType::kFloat64},
    {"HalfStorage", DType::kFloat16},  {"BFloat16Storage", DType::kBFloat16},
    {"LongStorage", DType::kInt64},    {"IntStorage", DType::kInt32},
    {"ShortStorage", DType::kInt16},   {"CharStorage", DType::kInt8},
    {"ByteStorage", DType::kUint8},    {"BoolStorage", DType::kBool},
};

bool ParseStorageType(const std::string& name, DType* dtype) {
  for (const auto& [type_name, type] : kStorageTypes) {
    if (name == type_name) {
      *dtype = type;
      return true;
    }
  }
  return false;
}

const char* StorageTypeName(DType dtype) {
  for (const auto& [type_name, type] : kStorageTypes) {
    if (type == dtype) return type_name;
  }
  return "?";
}

const char* KindName(Kind kind) {
  switch (kind) {
    case Kind::kNone:
      return "None";
    case Kind::kBool:
      return "bool";
    case Kind::kInt:
    case Kind::kBigInt:
      return "int";
    case Kind::kFloat:
      return "float";
    case Kind::kString:
      return "str";
    case Kind::kBytes:
      return "bytes";
    case Kind::kTuple:
      return "tuple";
    case Kind::kList:
      return "list";
    case Kind::kSet:
      return "set";
    case Kind::kDict:
      return "dict";
    case Kind::kGlobal:
      return "global";
    case Kind::kObject:
      return "object";
    case Kind::kStorage:
      return "storage";
    case Kind::kTensor:
      return "tensor";
  }
  return "?";
}

std::string JoinQuoted(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& item : items) out += (out.empty() ? "'" : ", '") + item + "'";
  return out.empty() ? "none" : out;
}

// An open torch.save archive.
class TorchArchive {
 public:
  explicit TorchArchive(const std::string& path) : path_(path) {
    std::error_code ec;
    file_size_ = std::filesystem::file_size(path, ec);
    if (ec) throw WeightsError(path + ": cannot open (" + ec.message() + ")");
    int code = 0;
    zip_.reset(zip_open(path.c_str(), ZIP_RDONLY | ZIP_CHECKCONS, &code));
    if (!zip_) {
      std::string hint;
      if (DetectWeightsFormat(path) == WeightsFormat::kTorchLegacy) {
        hint =
            " (this is the legacy torch.save format of PyTorch < 1.6; re-save it with "
            "torch.save(torch.load(f), f2) in PyTorch >= 1.6)";
      }
      throw WeightsError(path + ": not a readable torch.save zip archive: " + ZipOpenError(code) +
                         hint);
    }
    // The archive folder is the one holding data.pkl at the top level, e.g. "trans/data.pkl".
    const zip_int64_t n = zip_get_num_entries(zip_.get(), 0);
    for (zip_int64_t i = 0; i < n; ++i) {
      const char* name = zip_get_name(zip_.get(), i, 0);
      if (!name) continue;
      const std::string entry = name;
      const size_t slash = entry.find('/');
      if (slash != std::string::npos && entry.substr(slash) == "/data.pkl") {
        root_ = entry.substr(0, slash + 1);
      }
    }
    if (root_.empty()) {
      throw WeightsError(path + ": zip archive without <folder>/data.pkl: not a torch.save file");
    }
    const zip_int64_t byteorder = zip_name_locate(zip_.get(), (root_ + "byteorder").c_str(), 0);
    if (byteorder >= 0) {
      const std::vector<uint8_t> order = Read(byteorder, 16);
      if (std::string(order.begin(), order.end()) != "little") {
        throw WeightsError(path +
                           ": tensors are stored big-endian; only little-endian is supported");
      }
    }
  }

  std::string_view PickleBytes() {
    if (pickle_bytes_.empty()) {
      const zip_int64_t index = Locate("data.pkl");
      pickle_bytes_ = Read(index, kMaxPickleBytes);
    }
    return {reinterpret_cast<const char*>(pickle_bytes_.data()), pickle_bytes_.size()};
  }

  // The bytes of storage `key`, which must hold exactly `nbytes` bytes.
  std::shared_ptr<const uint8_t> Storage(const std::string& key, uint64_t nbytes) {
    const auto it = storages_.find(key);
    if (it != storages_.end()) return it->second;
    const zip_int64_t index = Locate("data/" + key);
    const uint64_t size = EntrySize(index, UINT64_MAX);  // bounded by the file's size
    if (size != nbytes) {
      throw WeightsError(path_ + ": storage '" + key + "' holds " + std::to_string(size) +
                         " bytes but the pickle describes " + std::to_string(nbytes) +
                         " (corrupted file?)");
    }
    std::shared_ptr<uint8_t> bytes = AllocateTensorBytes(nbytes);
    ReadInto(index, bytes.get(), nbytes);
    storages_.emplace(key, bytes);
    return bytes;
  }

  const std::string& path() const { return path_; }

 private:
  zip_int64_t Locate(const std::string& name) {
    const zip_int64_t index = zip_name_locate(zip_.get(), (root_ + name).c_str(), 0);
    if (index < 0) throw WeightsError(path_ + ": archive entry '" + root_ + name + "' is missing");
    return index;
  }

  std::vector<uint8_t> Read(zip_int64_t index, uint64_t limit) {
    std::vector<uint8_t> bytes(EntrySize(index, limit));
    ReadInto(index, bytes.data(), bytes.size());
    return bytes;
  }

  // The size of entry `index`, checked against `limit` and what the file can hold.
  uint64_t EntrySize(zip_int64_t index, uint64_t limit) {
    zip_stat_t stat;
    zip_stat_init(&stat);
    const char* name = zip_get_name(zip_.get(), index, 0);
    const std::string entry = name ? name : "?";
    if (zip_stat_index(zip_.get(), index, 0, &stat) != 0 || !(stat.valid & ZIP_STAT_SIZE)) {
      throw WeightsError(path_ + ": cannot stat archive entry '" + entry + "'");
    }
    // Bound the allocation by what the file can hold (stored entries; torch stores, never
    // compresses) and by the caller's limit.
    const bool stored = (stat.valid & ZIP_STAT_COMP_METHOD) && stat.comp_method == ZIP_CM_STORE;
    if (stat.size > limit || (stored && stat.size > file_size_) || stat.size > 64 * file_size_) {
      throw WeightsError(path_ + ": archive entry '" + entry + "' claims " +
                         std::to_string(stat.size) + " bytes, more than the file can hold or " +
                         std::to_string(limit) + " (corrupted file?)");
    }
    return stat.size;
  }

  // Reads all `size` bytes of entry `index` into `out`, verifying its CRC-32.
  void ReadInto(zip_int64_t index, uint8_t* out, uint64_t size) {
    const char* name = zip_get_name(zip_.get(), index, 0);
    const std::string entry = name ? name : "?";
    std::unique_ptr<zip_file_t, ZipFileClose> file(zip_fopen_index(zip_.get(), index, 0));
    if (!file) {
      throw WeightsError(path_ + ": cannot open archive entry '" + entry +
                         "': " + zip_error_strerror(zip_get_error(zip_.get())));
    }
    uint64_t done = 0;
    while (done < size) {
      const zip_int64_t got = zip_fread(file.get(), out + done, size - done);
      if (got <= 0) {
        throw WeightsError(path_ + ": reading archive entry '" + entry + "' failed after " +
                           std::to_string(done) + " of " + std::to_string(size) + " bytes: " +
                           zip_file_strerror(file.get()) + " (truncated or corrupted?)");
      }
      done += static_cast<uint64_t>(got);
    }
    // The CRC-32 is verified once the entry has been read to its end.
    char probe;
    if (zip_fread(file.get(), &probe, 1) < 0) {
      throw WeightsError(path_ + ": archive entry '" + entry +
                         "' is corrupted: " + zip_file_strerror(file.get()));
    }
    const int close = zip_fclose(file.release());
    if (close != 0) {
      throw WeightsError(path_ + ": archive entry '" + entry +
                         "' is corrupted: " + ZipOpenError(close));
    }
  }

  std::string path_;
  uint64_t file_size_ = 0;
  ZipHandle zip_;
  std::string root_;  // e.g. "trans/"
  std::vector<uint8_t> pickle_bytes_;
  std::map<std::string, std::shared_ptr<const uint8_t>> storages_;
};

// A contiguous copy (or alias) of the tensor `ref` describes.
TensorData Materialize(TorchArchive& archive, const Pickle& pickle, const std::string& name,
                       const pickle::TensorRef& ref) {
  const Value& storage = pickle.at(ref.storage);
  DType dtype;
  if (!ParseStorageType(storage.storage_type, &dtype)) {
    throw WeightsError(archive.path() + ": tensor '" + name + "' has unsupported storage type '" +
                       storage.storage_type + "'");
  }
  const uint64_t item = DTypeSize(dtype);
  const uint64_t storage_numel = static_cast<uint64_t>(storage.integer);
  if (storage_numel > (uint64_t{1} << 40)) {
    throw WeightsError(archive.path() + ": storage of tensor '" + name + "' is implausibly large");
  }
  // Extent check: the last element addressed must lie inside the storage.
  int64_t numel = 1;
  uint64_t last = static_cast<uint64_t>(ref.offset);
  bool contiguous = true;
  int64_t expected_stride = 1;
  for (size_t d = ref.shape.size(); d-- > 0;) {
    if (ref.shape[d] != 1 && ref.strides[d] != expected_stride) contiguous = false;
    expected_stride *= ref.shape[d];
    if (ref.shape[d] > 0 && ref.strides[d] > 0 &&
        static_cast<uint64_t>(ref.shape[d] - 1) >
            (uint64_t{1} << 40) / static_cast<uint64_t>(ref.strides[d])) {
      throw WeightsError(archive.path() + ": tensor '" + name + "' has an implausible shape");
    }
    if (ref.shape[d] > 0)
      last += static_cast<uint64_t>(ref.shape[d] - 1) * static_cast<uint64_t>(ref.strides[d]);
    numel *= ref.shape[d];
    if (numel > (int64_t{1} << 40)) {
      throw WeightsError(archive.path() + ": tensor '" + name + "' has an implausible shape");
    }
  }
  if (numel > 0 && last >= storage_numel) {
    throw WeightsError(archive.path() + ": tensor '" + name + "' of shape " +
                       ShapeString(ref.shape) + " reaches element " + std::to_string(last) +
                       " of a storage of " + std::to_string(storage_numel) + " elements");
  }
  const std::shared_ptr<const uint8_t> bytes = archive.Storage(storage.text, storage_numel * item);
  if (contiguous) {
    if (ref.offset == 0 && static_cast<uint64_t>(numel) == storage_numel) {
      return TensorData(dtype, ref.shape, bytes, bytes.get(), numel * item);  // no copy
    }
    const uint8_t* begin = bytes.get() + ref.offset * item;
    return TensorData(dtype, ref.shape, std::vector<uint8_t>(begin, begin + numel * item));
  }
  // A strided view: gather element by element in C order.
  std::vector<uint8_t> out(static_cast<size_t>(numel) * item);
  std::vector<int64_t> index(ref.shape.size(), 0);
  for (int64_t i = 0; i < numel; ++i) {
    int64_t source = ref.offset;
    for (size_t d = 0; d < index.size(); ++d) source += index[d] * ref.strides[d];
    std::memcpy(out.data() + i * item, bytes.get() + source * item, item);
    for (size_t d = index.size(); d-- > 0;) {
      if (++index[d] < ref.shape[d]) break;
      index[d] = 0;
    }
  }
  return TensorData(dtype, ref.shape, std::move(out));
}

const Value& TopLevelDict(const Pickle& pickle, const std::string& path) {
  const Value& top = pickle.at(pickle.root());
  if (top.kind != Kind::kDict) {
    throw WeightsError(path + ": the checkpoint's top-level object is a " +
                       std::string(KindName(top.kind)) + ", not a dict");
  }
  return top;
}

// --- writing ---

class PickleWriter {
 public:
  void Op(uint8_t op) { out_.push_back(static_cast<char>(op)); }
  void String(const std::string& s) {
    Op('X');
    Raw32(static_cast<uint32_t>(s.size()));
    out_ += s;
  }
  void Global(const std::string& module, const std::string& name) {
    Op('c');
    out_ += module + "\n" + name + "\n";
  }
  void Int(int64_t v) {
    if (v >= 0 && v < 256) {
      Op('K');
      out_.push_back(static_cast<char>(v));
    } else if (v >= 0 && v < 65536) {
      Op('M');
      out_.push_back(static_cast<char>(v & 0xff));
      out_.push_back(static_cast<char>(v >> 8));
    } else if (v >= INT32_MIN && v <= INT32_MAX) {
      Op('J');
      Raw32(static_cast<uint32_t>(static_cast<int32_t>(v)));
    } else {
      Op(0x8a);
      out_.push_back(8);
      for (int i = 0; i < 8; ++i)
        out_.push_back(static_cast<char>((static_cast<uint64_t>(v) >> (8 * i)) & 0xff));
    }
  }
  void IntTuple(const std::vector<int64_t>& values) {
    Op('(');
    for (int64_t v : values) Int(v);
    Op('t');
  }
  const std::string& bytes() const { return out_; }

 private:
  void Raw32(uint32_t v) {
    for (int i = 0; i < 4; ++i) out_.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
  }
  std::string out_;
};

}  // namespace

StateDict ReadTorchCheckpoint(const std::string& path, const std::string& entry) {
  TorchArchive archive(path);
  Pickle pickle;
  try {
    pickle = Pickle::Parse(archive.PickleBytes(), path + ": data.pkl");
  } catch (const pickle::PickleError& e) {
    throw WeightsError(e.what());
  }
  const Value* dict = &TopLevelDict(pickle, path);
  if (!entry.empty()) {
    dict = pickle.Find(*dict, entry);
    if (!dict) {
      throw WeightsError(
          path + ": the checkpoint has no entry '" + entry +
          "' (its top-level keys: " + JoinQuoted(pickle.Keys(TopLevelDict(pickle, path))) + ")");
    }
    if (dict->kind != Kind::kDict) {
      throw WeightsError(path + ": entry '" + entry + "' is a " + KindName(dict->kind) +
                         ", not a state dict");
    }
  }
  StateDict out;
  const std::string where = entry.empty() ? "the state dict" : "entry '" + entry + "'";
  for (const auto& [key_id, value_id] : dict->entries) {
    const Value& key = pickle.at(key_id);
    const Value& value = pickle.at(value_id);
    if (key.kind != Kind::kString) {
      throw WeightsError(path + ": " + where + " has a non-string key (a " + KindName(key.kind) +
                         ")");
    }
    if (value.kind != Kind::kTensor) {
      throw WeightsError(path + ": " + where + " maps '" + key.text + "' to a " +
                         KindName(value.kind) + ", not a tensor");
    }
    out.insert_or_assign(key.text, Materialize(archive, pickle, key.text, value.tensor));
  }
  return out;
}

std::vector<std::string> ListTorchCheckpointEntries(const std::string& path) {
  TorchArchive archive(path);
  try {
    const Pickle pickle = Pickle::Parse(archive.PickleBytes(), path + ": data.pkl");
    return pickle.Keys(TopLevelDict(pickle, path));
  } catch (const pickle::PickleError& e) {
    throw WeightsError(e.what());
  }
}

void WriteTorchCheckpoint(const std::string& path,
                          const std::vector<std::pair<std::string, StateDict>>& entries) {
  PickleWriter p;
  p.Op(0x80);
  p.Op(2);
  p.Op('}');
  std::vector<const TensorData*> storages;
  for (const auto& [top_key, state] : entries) {
    p.String(top_key);
    p.Global("collections", "OrderedDict");
    p.Op(')');
    p.Op('R');
    p.Op('(');
    for (const auto& [name, tensor] : state) {
      p.String(name);
      p.Global("torch._utils", "_rebuild_tensor_v2");
      p.Op('(');
      p.Op('(');  // persistent id ('storage', type, key, location, numel)
      p.String("storage");
      p.Global("torch", StorageTypeName(tensor.dtype()));
      p.String(std::to_string(storages.size()));
      p.String("cpu");
      p.Int(tensor.numel());
      p.Op('t');
      p.Op('Q');
      p.Int(0);
      p.IntTuple(tensor.shape());
      std::vector<int64_t> strides(tensor.shape().size());
      int64_t stride = 1;
      for (size_t d = strides.size(); d-- > 0;) {
        strides[d] = stride;
        stride *= tensor.shape()[d];
      }
      p.IntTuple(strides);
      p.Op(0x89);  // requires_grad = False
      p.Global("collections", "OrderedDict");
      p.Op(')');
      p.Op('R');
      p.Op('t');
      p.Op('R');
      storages.push_back(&tensor);
    }
    p.Op('u');
    p.Op('s');
  }
  p.Op('.');

  int code = 0;
  zip_t* zip = zip_open(path.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &code);
  if (!zip) throw WeightsError(path + ": cannot create: " + ZipOpenError(code));
  const std::string version = "3\n";
  auto add = [&](const std::string& name, const void* data, uint64_t size) {
    zip_source_t* source = zip_source_buffer(zip, data, size, 0);
    const zip_int64_t index =
        source ? zip_file_add(zip, ("archive/" + name).c_str(), source, ZIP_FL_OVERWRITE) : -1;
    if (index < 0) {
      if (source) zip_source_free(source);
      const std::string error = zip_error_strerror(zip_get_error(zip));
      zip_discard(zip);
      throw WeightsError(path + ": cannot add '" + name + "': " + error);
    }
    zip_set_file_compression(zip, index, ZIP_CM_STORE, 0);
  };
  add("data.pkl", p.bytes().data(), p.bytes().size());
  for (size_t i = 0; i < storages.size(); ++i) {
    add("data/" + std::to_string(i), storages[i]->data(), storages[i]->nbytes());
  }
  add("version", version.data(), version.size());
  if (zip_close(zip) != 0) {
    const std::string error = zip_error_strerror(zip_get_error(zip));
    zip_discard(zip);
    throw WeightsError(path + ": writing failed: " + error);
  }
}

}  // namespace kinema::model
