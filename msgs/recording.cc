#include "msgs/recording.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <map>
#include <utility>

#include "msgs/wire/reader.h"

namespace kinema::msgs {
namespace {

constexpr char kFileMagic[] = "KINEMABAG\n";
constexpr size_t kFileMagicSize = 10;
constexpr size_t kFileHeaderSize = kFileMagicSize + 2;
constexpr uint32_t kRecordMagic = 0x4345524B;  // "KREC" in little-endian byte order
constexpr size_t kRecordHeaderSize = 4 + 4 + 4 + 8 + 8;

std::string ErrnoText() { return std::strerror(errno); }

template <typename T>
void Put(std::string* out, T value) {
  char bytes[sizeof(T)];
  for (size_t i = 0; i < sizeof(T); ++i) bytes[i] = static_cast<char>((value >> (8 * i)) & 0xff);
  out->append(bytes, sizeof(T));
}

template <typename T>
T Get(const unsigned char* p) {
  using U = std::make_unsigned_t<T>;
  U value = 0;
  for (size_t i = 0; i < sizeof(T); ++i) value |= static_cast<U>(p[i]) << (8 * i);
  return static_cast<T>(value);
}

void WriteAll(int fd, const std::string& bytes, const std::string& path) {
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw RecordingError(path + ": write failed: " + ErrnoText());
    done += static_cast<size_t>(n);
  }
}

bool ReadAt(int fd, uint64_t offset, void* out, size_t size) {
  size_t done = 0;
  while (done < size) {
    const ssize_t n =
        ::pread(fd, static_cast<char*>(out) + done, size - done, static_cast<off_t>(offset + done));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    done += static_cast<size_t>(n);
  }
  return true;
}

uint32_t Crc(const std::string& bytes) {
  return static_cast<uint32_t>(
      crc32(0L, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(bytes.size())));
}

}  // namespace

UniqueFd::~UniqueFd() {
  if (fd_ >= 0) ::close(fd_);
}

UniqueFd& UniqueFd::operator=(UniqueFd&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = std::exchange(other.fd_, -1);
  }
  return *this;
}

// ---- RecordingWriter ------------------------------------------------------------------------

RecordingWriter::RecordingWriter(const std::string& path) : path_(path) {
  fd_ = UniqueFd(::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644));
  if (!fd_.valid()) throw RecordingError(path + ": cannot create: " + ErrnoText());
  const std::string index_path = path + ".idx";
  index_fd_ = UniqueFd(::open(index_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644));
  if (!index_fd_.valid()) throw RecordingError(index_path + ": cannot create: " + ErrnoText());
  std::string header(kFileMagic, kFileMagicSize);
  Put<uint16_t>(&header, kRecordingVersion);
  WriteAll(fd_.get(), header, path_);
  offset_ = header.size();
}

void RecordingWriter::Write(const Record& record) {
  if (record.topic.size() > kMaxRecordTopic || record.body.size() > kMaxRecordBody) {
    throw RecordingError(path_ + ": record too large (topic " +
                         std::to_string(record.topic.size()) + " bytes, body " +
                         std::to_string(record.body.size()) + " bytes)");
  }
  buffer_.clear();
  Put<uint32_t>(&buffer_, kRecordMagic);
  Put<uint32_t>(&buffer_, static_cast<uint32_t>(record.topic.size()));
  Put<uint32_t>(&buffer_, static_cast<uint32_t>(record.body.size()));
  Put<int64_t>(&buffer_, record.receive_wall_ns);
  Put<int64_t>(&buffer_, record.receive_mono_ns);
  buffer_ += record.topic;
  buffer_ += record.body;
  Put<uint32_t>(&buffer_, Crc(buffer_));
  WriteAll(fd_.get(), buffer_, path_);  // one write: a kill leaves at most this record partial
  std::string index;
  Put<uint64_t>(&index, offset_);
  WriteAll(index_fd_.get(), index, path_ + ".idx");
  offset_ += buffer_.size();
  ++records_;
}

// ---- RecordingReader ------------------------------------------------------------------------

std::string DescribeDamage(const RecordingDamage& damage) {
  if (!damage.any()) return "no damage";
  return std::to_string(damage.skipped_bytes) + " bytes skipped in " +
         (damage.regions == 1
              ? std::string("1 damaged region at offset ")
              : std::to_string(damage.regions) + " damaged regions, the first at offset ") +
         std::to_string(damage.first_offset);
}

RecordingReader::RecordingReader(const std::string& path) : path_(path) {
  fd_ = UniqueFd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
  if (!fd_.valid()) throw RecordingError(path + ": cannot open: " + ErrnoText());
  struct stat info {};
  ::fstat(fd_.get(), &info);
  size_ = static_cast<uint64_t>(info.st_size);
  unsigned char header[kFileHeaderSize];
  if (!ReadAt(fd_.get(), 0, header, sizeof(header)) ||
      std::memcmp(header, kFileMagic, kFileMagicSize) != 0) {
    throw RecordingError(path + ": not a kinema recording (bad file header)");
  }
  const uint16_t version = Get<uint16_t>(header + kFileMagicSize);
  if (version == 0 || version > kRecordingVersion) {
    throw RecordingError(path + ": recording is format version " + std::to_string(version) +
                         " but this software only reads versions 1 to " +
                         std::to_string(kRecordingVersion));
  }
  offset_ = kFileHeaderSize;
}

void RecordingReader::Rewind() {
  offset_ = kFileHeaderSize;
  damage_ = {};
}

uint64_t RecordingReader::RecordAt(uint64_t offset, Record* out) {
  if (offset > size_ || size_ - offset < kRecordHeaderSize + 4) return 0;
  unsigned char head[kRecordHeaderSize];
  if (!ReadAt(fd_.get(), offset, head, sizeof(head))) return 0;
  const uint32_t magic = Get<uint32_t>(head);
  const uint32_t topic_size = Get<uint32_t>(head + 4);
  const uint32_t body_size = Get<uint32_t>(head + 8);
  if (magic != kRecordMagic || topic_size > kMaxRecordTopic || body_size > kMaxRecordBody) {
    return 0;
  }
  const uint64_t total = kRecordHeaderSize + uint64_t{topic_size} + body_size + 4;
  if (size_ - offset < total) return 0;
  buffer_.resize(static_cast<size_t>(total - kRecordHeaderSize));
  if (!ReadAt(fd_.get(), offset + kRecordHeaderSize, buffer_.data(), buffer_.size())) return 0;
  const size_t payload = buffer_.size() - 4;  // topic and body
  uLong crc = crc32(0L, head, static_cast<uInt>(sizeof(head)));
  crc = crc32(crc, reinterpret_cast<const Bytef*>(buffer_.data()), static_cast<uInt>(payload));
  const uint32_t stored =
      Get<uint32_t>(reinterpret_cast<const unsigned char*>(buffer_.data()) + payload);
  if (static_cast<uint32_t>(crc) != stored) return 0;
  if (out != nullptr) {
    out->receive_wall_ns = Get<int64_t>(head + 12);
    out->receive_mono_ns = Get<int64_t>(head + 20);
    out->topic.assign(buffer_.data(), topic_size);
    out->body.assign(buffer_.data() + topic_size, body_size);
  }
  return total;
}

uint64_t RecordingReader::FindRecord(uint64_t from, Record* out, uint64_t* size) {
  // Reads the file in windows and checks only the offsets where the magic's bytes are, found
  // with memchr. Consecutive windows overlap by three bytes, so a magic cut by a window's end is
  // found whole in the next one.
  constexpr size_t kWindow = 64 << 10;
  constexpr size_t kMagicSize = 4;
  const char magic[kMagicSize] = {'K', 'R', 'E', 'C'};  // kRecordMagic, little-endian
  scan_.resize(kWindow);
  uint64_t window = from;
  while (window < size_ && size_ - window >= kRecordHeaderSize + 4) {
    const size_t n = static_cast<size_t>(std::min<uint64_t>(kWindow, size_ - window));
    if (!ReadAt(fd_.get(), window, scan_.data(), n)) break;
    const char* const begin = scan_.data();
    const char* const last = begin + n - kMagicSize;  // the last offset a whole magic fits at
    for (const char* p = begin; p <= last; ++p) {
      p = static_cast<const char*>(std::memchr(p, magic[0], static_cast<size_t>(last - p) + 1));
      if (p == nullptr) break;
      if (std::memcmp(p, magic, kMagicSize) != 0) continue;
      const uint64_t candidate = window + static_cast<uint64_t>(p - begin);
      *size = RecordAt(candidate, out);
      if (*size > 0) return candidate;
    }
    window += n - (kMagicSize - 1);
  }
  *size = 0;
  return size_;
}

std::optional<Record> RecordingReader::Next() {
  if (offset_ >= size_) return std::nullopt;
  Record record;
  uint64_t size = RecordAt(offset_, &record);
  if (size == 0) {
    const uint64_t next = FindRecord(offset_ + 1, &record, &size);
    if (!damage_.any()) damage_.first_offset = offset_;
    ++damage_.regions;
    damage_.skipped_bytes += next - offset_;
    offset_ = next;
    if (size == 0) return std::nullopt;
  }
  offset_ += size;
  return record;
}

RecordingDamage RecordingReader::CheckAll() {
  Rewind();
  while (Next()) {
  }
  const RecordingDamage damage = damage_;
  Rewind();
  return damage;
}

uint64_t RecordingReader::CountRecords() {
  const uint64_t saved_offset = offset_;
  const RecordingDamage saved_damage = damage_;
  // The index is trusted only if its last offset holds an intact record ending at the file end.
  const std::string index_path = path_ + ".idx";
  const UniqueFd index(::open(index_path.c_str(), O_RDONLY | O_CLOEXEC));
  if (index.valid()) {
    struct stat info {};
    ::fstat(index.get(), &info);
    const uint64_t entries = static_cast<uint64_t>(info.st_size) / 8;
    unsigned char last[8];
    if (entries > 0 && ReadAt(index.get(), (entries - 1) * 8, last, 8)) {
      const uint64_t offset = Get<uint64_t>(last);
      const uint64_t size = offset >= kFileHeaderSize ? RecordAt(offset, nullptr) : 0;
      if (size > 0 && offset + size == size_) return entries;
    }
  }
  Rewind();
  uint64_t count = 0;
  while (Next()) ++count;
  offset_ = saved_offset;
  damage_ = saved_damage;
  return count;
}

RecordingSummary SummarizeRecording(const std::string& path) {
  RecordingReader reader(path);
  RecordingSummary summary;
  std::map<std::string, size_t> slot;
  int64_t first = 0, last = 0;
  while (std::optional<Record> record = reader.Next()) {
    if (summary.records == 0) first = record->receive_mono_ns;
    last = record->receive_mono_ns;
    ++summary.records;
    summary.bytes += record->body.size();
    auto [it, inserted] = slot.try_emplace(record->topic, summary.topics.size());
    if (inserted) {
      std::string type = "?";
      try {
        type = wire::PeekEnvelope(record->body).type;
      } catch (const DecodeError&) {
      }
      summary.topics.push_back({record->topic, type, 0});
    }
    ++summary.topics[it->second].count;
  }
  summary.duration_s = static_cast<double>(last - first) / 1e9;
  summary.damage = reader.damage();
  return summary;
}

}  // namespace kinema::msgs
