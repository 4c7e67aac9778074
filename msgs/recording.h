// Recordings ("bags"): append-only files of received messages, written by `kinema_bag record`
// and replayed by `kinema_bag play`.
//
// Format, version 1 (all integers little-endian):
//   file header  "KINEMABAG\n" (10 bytes), u16 version = 1
//   record       u32 magic 0x4345524B ("KREC"), u32 topic size, u32 body size,
//                i64 receive wall-clock ns, i64 receive steady-clock ns,
//                topic bytes, body bytes (the msgpack message as received),
//                u32 CRC-32 (zlib) of everything in the record before it
// Each record reaches the file with one write(2), so after `kill -9` the file holds every
// complete record and at most one partial one at the end. The index "<file>.idx" holds one u64
// offset per record; it is a convenience for counting, checked against the data and ignored
// when it disagrees.
//
// Damage: a record is intact when its magic is there, its sizes are within the limits below and
// fit in the file, and its CRC matches. Anything else (a flipped byte anywhere in a record, a
// partial record at the end) is damage: the reader skips it by scanning forward for the next
// offset that holds an intact record and goes on from there, so damage loses only the records
// it touches. How many records a damaged region held cannot be known (its sizes may be the
// damaged bytes); the reader counts the damaged regions and the bytes skipped instead.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace kinema::msgs {

class RecordingError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr uint16_t kRecordingVersion = 1;
inline constexpr uint32_t kMaxRecordTopic = 1024;      // bytes
inline constexpr uint32_t kMaxRecordBody = 64u << 20;  // bytes

// What a reader skipped: damaged regions (maximal runs of bytes between intact records, or
// between the last intact record and the end of the file) and their total size.
struct RecordingDamage {
  uint64_t regions = 0;
  uint64_t skipped_bytes = 0;
  uint64_t first_offset = 0;  // file offset of the first damaged region (0: none)
  bool any() const { return regions > 0; }
};
// "120 bytes skipped in 1 damaged region at offset 5000" (several: "... regions, the first at
// offset ..."); "no damage" when there is none.
std::string DescribeDamage(const RecordingDamage& damage);

struct Record {
  std::string topic;
  std::string body;
  int64_t receive_wall_ns = 0;  // wall clock when received, ns since the Unix epoch
  int64_t receive_mono_ns = 0;  // steady clock when received: replay timing uses this
};

// An owned POSIX file descriptor (closed on destruction); move-only.
class UniqueFd {
 public:
  UniqueFd() = default;
  explicit UniqueFd(int fd) : fd_(fd) {}
  ~UniqueFd();
  UniqueFd(UniqueFd&& other) noexcept : fd_(other.fd_) { other.fd_ = -1; }
  UniqueFd& operator=(UniqueFd&& other) noexcept;
  UniqueFd(const UniqueFd&) = delete;
  UniqueFd& operator=(const UniqueFd&) = delete;
  int get() const { return fd_; }
  bool valid() const { return fd_ >= 0; }

 private:
  int fd_ = -1;
};

// Appends records; move-only. Every Write is on disk (in the kernel's cache) when it returns.
class RecordingWriter {
 public:
  // Creates (or truncates) `path` and "<path>.idx". Throws RecordingError naming the path.
  explicit RecordingWriter(const std::string& path);

  // Throws RecordingError if the topic or body exceeds the limits above or the write fails.
  void Write(const Record& record);
  uint64_t records() const { return records_; }
  uint64_t bytes() const { return offset_; }

 private:
  UniqueFd fd_;
  UniqueFd index_fd_;
  uint64_t offset_ = 0;
  uint64_t records_ = 0;
  std::string path_;
  std::string buffer_;  // one record, reused
};

// Reads records in order, skipping damage (see the format above); move-only.
class RecordingReader {
 public:
  // Opens `path` and checks the header. Throws RecordingError: not a recording, or a newer
  // format version (naming both versions).
  explicit RecordingReader(const std::string& path);

  // The next intact record; nullopt at the end. Damage before it is skipped and added to
  // damage().
  std::optional<Record> Next();
  // Back to the first record; the damage count starts over.
  void Rewind();

  // What Next() skipped since the start (or the last Rewind()).
  const RecordingDamage& damage() const { return damage_; }
  // Reads the whole file from the start and returns its damage, leaving the reader at the start.
  RecordingDamage CheckAll();
  // The records the file holds: from the index when its last entry is an intact record that ends
  // at the file end (fast, and blind to damage before that record), otherwise by reading (the
  // intact records). Leaves the reading position and damage() as they were.
  uint64_t CountRecords();

 private:
  // The size of the intact record at `offset` (filling `out` if given), or 0 if there is none.
  uint64_t RecordAt(uint64_t offset, Record* out);
  // The offset of the first intact record at or after `from` (filling `out` and `size`), or the
  // file size if there is none.
  uint64_t FindRecord(uint64_t from, Record* out, uint64_t* size);

  UniqueFd fd_;
  uint64_t offset_ = 0;
  uint64_t size_ = 0;
  RecordingDamage damage_;
  std::string path_;
  std::string buffer_;  // one record's bytes after its header, reused
  std::string scan_;    // the window FindRecord searches, reused
};

// Summary for `kinema_bag info`.
struct RecordingSummary {
  uint64_t records = 0;
  uint64_t bytes = 0;
  double duration_s = 0.0;  // from the first to the last receive time
  struct TopicCount {
    std::string topic;
    std::string type;  // message "type" tag of its first record ("?" if undecodable)
    uint64_t count = 0;
  };
  std::vector<TopicCount> topics;
  RecordingDamage damage;  // what was skipped; the counts above are of the intact records
};
RecordingSummary SummarizeRecording(const std::string& path);

}  // namespace kinema::msgs
