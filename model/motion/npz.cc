#include "model/motion/npz.h"

#include <zip.h>

#include <filesystem>
#include <set>
#include <system_error>

namespace kinema::model {
namespace {

struct ZipDiscard {
  void operator()(zip_t* archive) const { zip_discard(archive); }
};
using ZipHandle = std::unique_ptr<zip_t, ZipDiscard>;

struct ZipFileClose {
  void operator()(zip_file_t* file) const { zip_fclose(file); }
};

struct ZipErrorText {
  zip_error_t error;
  explicit ZipErrorText(int code) { zip_error_init_with_code(&error, code); }
  ~ZipErrorText() { zip_error_fini(&error); }
  std::string str() { return zip_error_strerror(&error); }
};

std::string MemberName(const std::string& key) { return key + ".npy"; }

}  // namespace

struct NpzArchive::Impl {
  std::string source;
  std::string bytes;  // backing store of an in-memory archive (libzip reads it in place)
  ZipHandle zip;
};

NpzArchive::NpzArchive(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
NpzArchive::NpzArchive(NpzArchive&&) noexcept = default;
NpzArchive& NpzArchive::operator=(NpzArchive&&) noexcept = default;
NpzArchive::~NpzArchive() = default;

NpzArchive NpzArchive::Open(const std::string& path) {
  std::error_code error;
  if (std::filesystem::is_regular_file(path, error) &&
      std::filesystem::file_size(path, error) == 0) {
    throw NpzError(path + ": cannot open as an .npz (zip) archive: the file is empty");
  }
  int code = 0;
  zip_t* archive = zip_open(path.c_str(), ZIP_RDONLY | ZIP_CHECKCONS, &code);
  if (archive == nullptr) {
    throw NpzError(path + ": cannot open as an .npz (zip) archive: " + ZipErrorText(code).str());
  }
  auto impl = std::make_unique<Impl>();
  impl->source = path;
  impl->zip.reset(archive);
  return NpzArchive(std::move(impl));
}

NpzArchive NpzArchive::FromBytes(std::string bytes, const std::string& source) {
  // libzip takes an empty input for a new, empty archive; as an .npz it is simply not one.
  if (bytes.empty()) {
    throw NpzError(source + ": cannot open as an .npz (zip) archive: no bytes");
  }
  auto impl = std::make_unique<Impl>();
  impl->source = source;
  impl->bytes = std::move(bytes);
  zip_error_t error;
  zip_error_init(&error);
  zip_source_t* zsource =
      zip_source_buffer_create(impl->bytes.data(), impl->bytes.size(), 0, &error);
  zip_t* archive = nullptr;
  if (zsource != nullptr) {
    archive = zip_open_from_source(zsource, ZIP_RDONLY | ZIP_CHECKCONS, &error);
    if (archive == nullptr) zip_source_free(zsource);
  }
  if (archive == nullptr) {
    const std::string reason = zip_error_strerror(&error);
    zip_error_fini(&error);
    throw NpzError(source + ": cannot open as an .npz (zip) archive: " + reason);
  }
  zip_error_fini(&error);
  impl->zip.reset(archive);
  return NpzArchive(std::move(impl));
}

const std::string& NpzArchive::source() const { return impl_->source; }

std::vector<std::string> NpzArchive::Keys() const {
  std::vector<std::string> keys;
  const zip_int64_t count = zip_get_num_entries(impl_->zip.get(), 0);
  for (zip_int64_t i = 0; i < count; ++i) {
    const char* name = zip_get_name(impl_->zip.get(), static_cast<zip_uint64_t>(i), 0);
    if (name == nullptr) continue;
    std::string key = name;
    if (key.size() > 4 && key.compare(key.size() - 4, 4, ".npy") == 0) key.resize(key.size() - 4);
    keys.push_back(key);
  }
  return keys;
}

bool NpzArchive::Contains(const std::string& key) const {
  return zip_name_locate(impl_->zip.get(), MemberName(key).c_str(), 0) >= 0;
}

NpyArray NpzArchive::Read(const std::string& key) const {
  const std::string name = MemberName(key);
  const std::string where = impl_->source + ": member '" + name + "'";
  zip_t* archive = impl_->zip.get();
  const zip_int64_t index = zip_name_locate(archive, name.c_str(), 0);
  if (index < 0) {
    std::string keys;
    for (const std::string& k : Keys()) keys += (keys.empty() ? "" : ", ") + k;
    throw NpzError(impl_->source + ": no array '" + key + "' (the archive holds: " + keys + ")");
  }
  zip_stat_t stat;
  zip_stat_init(&stat);
  if (zip_stat_index(archive, static_cast<zip_uint64_t>(index), 0, &stat) != 0 ||
      (stat.valid & ZIP_STAT_SIZE) == 0) {
    throw NpzError(where + ": cannot read its size: " + zip_strerror(archive));
  }
  if (stat.size > kMaxMemberBytes) {
    throw NpzError(where + " holds " + std::to_string(stat.size) + " bytes, more than the " +
                   std::to_string(kMaxMemberBytes) + " this reader accepts");
  }
  std::unique_ptr<zip_file_t, ZipFileClose> file(
      zip_fopen_index(archive, static_cast<zip_uint64_t>(index), 0));
  if (file == nullptr) throw NpzError(where + ": cannot open: " + zip_strerror(archive));
  std::string bytes(static_cast<size_t>(stat.size), '\0');
  zip_uint64_t done = 0;
  while (done < stat.size) {
    const zip_int64_t got = zip_fread(file.get(), bytes.data() + done, stat.size - done);
    if (got < 0) throw NpzError(where + ": read failed: " + zip_file_strerror(file.get()));
    if (got == 0) break;
    done += static_cast<zip_uint64_t>(got);
  }
  if (done != stat.size) {
    throw NpzError(where + ": truncated: read " + std::to_string(done) + " of " +
                   std::to_string(stat.size) + " bytes");
  }
  // libzip verifies the CRC when a read reaches the end of the member.
  char extra = 0;
  const zip_int64_t tail = zip_fread(file.get(), &extra, 1);
  if (tail < 0) throw NpzError(where + ": read failed: " + zip_file_strerror(file.get()));
  if (tail > 0)
    throw NpzError(where + ": longer than its declared " + std::to_string(stat.size) + " bytes");
  return ParseNpy(bytes, impl_->source + ":" + name);
}

void WriteNpz(const std::string& path,
              const std::vector<std::pair<std::string, NpyArray>>& arrays) {
  std::vector<std::string> members;  // must outlive zip_close, which reads them
  std::set<std::string> seen;
  for (const auto& [key, array] : arrays) {
    if (!seen.insert(key).second) throw NpzError(path + ": key '" + key + "' appears twice");
    members.push_back(SerializeNpy(array));
  }
  int code = 0;
  ZipHandle archive(zip_open(path.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &code));
  if (archive == nullptr) {
    throw NpzError(path + ": cannot create: " + ZipErrorText(code).str());
  }
  for (size_t i = 0; i < arrays.size(); ++i) {
    zip_source_t* source =
        zip_source_buffer(archive.get(), members[i].data(), members[i].size(), 0);
    const std::string name = MemberName(arrays[i].first);
    const zip_int64_t index =
        source == nullptr ? -1 : zip_file_add(archive.get(), name.c_str(), source, 0);
    if (index < 0) {
      if (source != nullptr) zip_source_free(source);
      throw NpzError(path + ": cannot add '" + name + "': " + zip_strerror(archive.get()));
    }
    zip_set_file_compression(archive.get(), static_cast<zip_uint64_t>(index), ZIP_CM_STORE, 0);
  }
  if (zip_close(archive.get()) != 0) {
    throw NpzError(path + ": cannot write: " + zip_strerror(archive.get()));
  }
  archive.release();  // zip_close freed it
}

}  // namespace kinema::model
