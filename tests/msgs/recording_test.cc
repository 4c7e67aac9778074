#include "msgs/recording.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <random>
#include <sstream>

namespace kinema::msgs {
namespace {

std::string TempPath(const std::string& name) {
  return "/tmp/kinema-recording-test-" + std::to_string(::getpid()) + "-" + name;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void WriteFile(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

std::vector<Record> Sample() {
  std::vector<Record> records;
  for (int i = 0; i < 20; ++i) {
    records.push_back({i % 2 ? "motion/smpl" : "robot/frame", std::string(50 + i, char('a' + i)),
                       1700000000000000000 + i, 1000 + 33'333'333LL * i});
  }
  records.push_back({"empty/body", "", 1, 2});
  return records;
}

// Writes `records` to `path`; returns each record's offset, then the file size.
std::vector<size_t> WriteRecords(const std::string& path, const std::vector<Record>& records) {
  RecordingWriter writer(path);
  std::vector<size_t> offsets;
  for (const Record& r : records) {
    offsets.push_back(writer.bytes());
    writer.Write(r);
  }
  offsets.push_back(writer.bytes());
  return offsets;
}

// Bytes that hold no record: random, with the record magic now and then (followed by sizes within
// the limits) so that the reader has candidates to reject.
std::string Garbage(size_t size, uint32_t seed) {
  std::mt19937 random(seed);
  std::string bytes(size, '\0');
  for (char& c : bytes) c = static_cast<char>(random() & 0xff);
  for (size_t at = 100; at + 12 <= size; at += 997) {
    bytes.replace(at, 12, std::string("KREC\x05\0\0\0\x10\0\0\0", 12));
  }
  return bytes;
}

std::vector<Record> ReadAll(RecordingReader& reader) {
  std::vector<Record> records;
  while (std::optional<Record> r = reader.Next()) records.push_back(*r);
  return records;
}

void ExpectSame(const std::vector<Record>& a, const std::vector<Record>& b, size_t n) {
  ASSERT_GE(a.size(), n);
  ASSERT_GE(b.size(), n);
  for (size_t i = 0; i < n; ++i) {
    EXPECT_EQ(a[i].topic, b[i].topic) << i;
    EXPECT_EQ(a[i].body, b[i].body) << i;
    EXPECT_EQ(a[i].receive_wall_ns, b[i].receive_wall_ns) << i;
    EXPECT_EQ(a[i].receive_mono_ns, b[i].receive_mono_ns) << i;
  }
}

TEST(RecordingTest, RecordsRoundTripByteForByte) {
  const std::string path = TempPath("roundtrip.kbag");
  const std::vector<Record> records = Sample();
  {
    RecordingWriter writer(path);
    for (const Record& r : records) writer.Write(r);
    EXPECT_EQ(writer.records(), records.size());
  }
  RecordingReader reader(path);
  const std::vector<Record> back = ReadAll(reader);
  ASSERT_EQ(back.size(), records.size());
  ExpectSame(records, back, records.size());
  EXPECT_FALSE(reader.damage().any());
  EXPECT_EQ(reader.damage().skipped_bytes, 0u);
  EXPECT_EQ(DescribeDamage(reader.damage()), "no damage");
  EXPECT_EQ(reader.CountRecords(), records.size());
  reader.Rewind();
  EXPECT_EQ(ReadAll(reader).size(), records.size());

  const RecordingSummary summary = SummarizeRecording(path);
  EXPECT_EQ(summary.records, records.size());
  ASSERT_EQ(summary.topics.size(), 3u);
  EXPECT_EQ(summary.topics[0].topic, "robot/frame");
  EXPECT_EQ(summary.topics[0].count, 10u);
  EXPECT_EQ(summary.topics[0].type, "?");  // the sample bodies are not messages
}

TEST(RecordingTest, EveryTruncationKeepsAllCompleteRecords) {
  const std::string path = TempPath("truncate.kbag");
  const std::vector<Record> records = Sample();
  {
    RecordingWriter writer(path);
    for (const Record& r : records) writer.Write(r);
  }
  const std::string full = ReadFile(path);
  // Record boundaries: after the 12-byte header, each record is 28 + topic + body + 4 bytes.
  std::vector<size_t> ends = {12};
  for (const Record& r : records) ends.push_back(ends.back() + 32 + r.topic.size() + r.body.size());
  ASSERT_EQ(ends.back(), full.size());
  const std::string cut = TempPath("cut.kbag");
  for (size_t size = 12; size <= full.size(); size += 7) {
    WriteFile(cut, full.substr(0, size));
    RecordingReader reader(cut);
    const std::vector<Record> back = ReadAll(reader);
    const size_t complete =
        static_cast<size_t>(std::upper_bound(ends.begin(), ends.end(), size) - ends.begin() - 1);
    ASSERT_EQ(back.size(), complete) << "size " << size;
    ExpectSame(records, back, complete);
    // A partial record at the end is damage like any other: one region, up to the end.
    EXPECT_EQ(reader.damage().skipped_bytes, size - ends[complete]) << "size " << size;
    EXPECT_EQ(reader.damage().regions, size == ends[complete] ? 0u : 1u) << "size " << size;
    if (size != ends[complete]) {
      EXPECT_EQ(reader.damage().first_offset, ends[complete]) << "size " << size;
    }
    // The index (complete) no longer matches the file: counting falls back to scanning.
    EXPECT_EQ(reader.CountRecords(), complete);
  }
}

// Reads `bytes` as a recording and checks that exactly the records not in `lost` come back,
// with the given damage.
void ExpectReads(const std::string& path, const std::string& bytes,
                 const std::vector<Record>& records, const std::vector<size_t>& lost,
                 uint64_t regions, uint64_t skipped, uint64_t first_offset) {
  WriteFile(path, bytes);
  std::vector<Record> expected;
  for (size_t i = 0; i < records.size(); ++i) {
    if (std::find(lost.begin(), lost.end(), i) == lost.end()) expected.push_back(records[i]);
  }
  RecordingReader reader(path);
  const std::vector<Record> back = ReadAll(reader);
  ASSERT_EQ(back.size(), expected.size());
  ExpectSame(expected, back, expected.size());
  EXPECT_EQ(reader.damage().regions, regions);
  EXPECT_EQ(reader.damage().skipped_bytes, skipped);
  EXPECT_EQ(reader.damage().first_offset, first_offset);
  EXPECT_EQ(reader.CheckAll().skipped_bytes, skipped);  // and from the start again
  EXPECT_EQ(ReadAll(reader).size(), expected.size());
}

TEST(RecordingTest, AFlippedByteAnywhereInARecordLosesThatRecordOnly) {
  const std::string path = TempPath("flip.kbag");
  const std::vector<Record> records = Sample();
  const std::vector<size_t> at = WriteRecords(path, records);
  const std::string full = ReadFile(path);
  const size_t k = 7;
  const uint64_t size = at[k + 1] - at[k];
  // The magic, the topic and body sizes (low and high bytes), both times, the topic, the body's
  // first, middle and last bytes, the CRC.
  const size_t topic = records[k].topic.size();
  const size_t body = 28 + topic;
  for (const size_t within : std::vector<size_t>{0, 3, 4, 7, 8, 11, 12, 19, 20, 27, 28, body,
                                                 body + 25, size - 5, size - 4, size - 1}) {
    for (const unsigned char mask : {0x01, 0x80}) {
      std::string bytes = full;
      bytes[at[k] + within] = static_cast<char>(bytes[at[k] + within] ^ mask);
      SCOPED_TRACE("byte " + std::to_string(within) + " mask " + std::to_string(mask));
      ExpectReads(path, bytes, records, {k}, 1, size, at[k]);
    }
  }
}

TEST(RecordingTest, DamageInTheFirstRecordLosesOnlyIt) {
  const std::string path = TempPath("first.kbag");
  const std::vector<Record> records = Sample();
  const std::vector<size_t> at = WriteRecords(path, records);
  std::string bytes = ReadFile(path);
  bytes[at[0] + 1] ^= 0x10;  // the magic
  ExpectReads(path, bytes, records, {0}, 1, at[1] - at[0], at[0]);
}

TEST(RecordingTest, SeveralDamagedRegionsAreCountedApart) {
  const std::string path = TempPath("several.kbag");
  const std::vector<Record> records = Sample();
  const std::vector<size_t> at = WriteRecords(path, records);
  std::string bytes = ReadFile(path);
  bytes[at[2] + 40] ^= 0x01;  // records 2 and 3: one region
  bytes[at[3] + 9] ^= 0x01;
  bytes[at[10] + 2] ^= 0x01;  // record 10
  bytes.resize(at[20] + 17);  // the last record partial, as after kill -9
  const uint64_t skipped = (at[4] - at[2]) + (at[11] - at[10]) + 17;
  ExpectReads(path, bytes, records, {2, 3, 10, 20}, 3, skipped, at[2]);
  RecordingReader reader(path);
  EXPECT_EQ(DescribeDamage(reader.CheckAll()),
            std::to_string(skipped) + " bytes skipped in 3 damaged regions, the first at offset " +
                std::to_string(at[2]));
}

TEST(RecordingTest, GarbageBetweenRecordsIsSkippedWhereverTheScanWindowsMeet) {
  // The scan reads 64 KiB windows from the byte after the damage's start; a next record whose
  // magic begins at 65533..65535 bytes into the first window is cut by the window's end.
  const std::string path = TempPath("garbage.kbag");
  const std::vector<Record> records = Sample();
  const std::vector<size_t> at = WriteRecords(path, records);
  const std::string full = ReadFile(path);
  for (size_t gap = (64 << 10) - 4; gap <= (64 << 10) + 4; ++gap) {
    SCOPED_TRACE("gap " + std::to_string(gap));
    std::string bytes =
        full.substr(0, at[5]) + Garbage(gap, static_cast<uint32_t>(gap)) + full.substr(at[5]);
    ExpectReads(path, bytes, records, {}, 1, gap, at[5]);
  }
  // A long stretch of garbage, many windows, with the next record at the end.
  const std::string bytes = full.substr(0, at[5]) + Garbage(1 << 20, 7) + full.substr(at[5]);
  ExpectReads(path, bytes, records, {}, 1, 1 << 20, at[5]);
}

TEST(RecordingTest, AMagicInsideADamagedRecordIsNoRecord) {
  const std::string path = TempPath("inner.kbag");
  std::vector<Record> records = Sample();
  // A body that holds a whole record of its own, except its CRC, which cannot match.
  std::string inner("KREC\x03\0\0\0\x02\0\0\0", 12);
  inner += std::string(16, '\0') + "top" + "ab" + "\0\0\0\0";
  records[4].body = "xxKRECyy" + inner + "zz";
  const std::vector<size_t> at = WriteRecords(path, records);
  std::string bytes = ReadFile(path);
  bytes[at[4] + 8] ^= 0x01;  // the body size
  ExpectReads(path, bytes, records, {4}, 1, at[5] - at[4], at[4]);
}

TEST(RecordingTest, AFileOfGarbageAfterTheHeaderHasNoRecords) {
  const std::string path = TempPath("allgarbage.kbag");
  for (const size_t size : {size_t{1}, size_t{31}, size_t{32}, size_t{5000}, size_t{300000}}) {
    SCOPED_TRACE("size " + std::to_string(size));
    ExpectReads(path, std::string("KINEMABAG\n\x01\x00", 12) + Garbage(size, 3), {}, {}, 1, size,
                12);
  }
  ExpectReads(path, std::string("KINEMABAG\n\x01\x00", 12), {}, {}, 0, 0, 0);  // empty: intact
}

TEST(RecordingTest, CountingKeepsTheReadingPositionAndTheDamage) {
  const std::string path = TempPath("count.kbag");
  const std::vector<Record> records = Sample();
  const std::vector<size_t> at = WriteRecords(path, records);
  std::string bytes = ReadFile(path);
  bytes[at[3] + 30] ^= 0x04;
  WriteFile(path, bytes);
  RecordingReader reader(path);
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(reader.Next().has_value());
  EXPECT_EQ(reader.damage().regions, 1u);
  // The index is intact and its last record ends the file: it counts what was written.
  EXPECT_EQ(reader.CountRecords(), records.size());
  EXPECT_EQ(reader.damage().regions, 1u);
  const std::optional<Record> next = reader.Next();
  ASSERT_TRUE(next.has_value());
  EXPECT_EQ(next->body, records[6].body);
  // Without the index, counting reads: the intact records.
  ::unlink((path + ".idx").c_str());
  EXPECT_EQ(reader.CountRecords(), records.size() - 1);
  EXPECT_EQ(reader.Next()->body, records[7].body);
}

TEST(RecordingTest, BadHeadersAreClearErrors) {
  const std::string path = TempPath("bad.kbag");
  WriteFile(path, "not a recording at all");
  try {
    RecordingReader reader(path);
    ADD_FAILURE();
  } catch (const RecordingError& e) {
    EXPECT_NE(std::string(e.what()).find("not a kinema recording"), std::string::npos);
  }
  WriteFile(path, std::string("KINEMABAG\n\x07\x00", 12));
  try {
    RecordingReader reader(path);
    ADD_FAILURE();
  } catch (const RecordingError& e) {
    EXPECT_NE(std::string(e.what()).find("format version 7 but this software only reads "
                                         "versions 1 to 1"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(RecordingReader("/nonexistent/x.kbag"), RecordingError);
  EXPECT_THROW(RecordingWriter("/nonexistent/dir/x.kbag"), RecordingError);
  RecordingWriter writer(path);
  EXPECT_THROW(writer.Write({std::string(kMaxRecordTopic + 1, 't'), "", 0, 0}), RecordingError);
}

}  // namespace
}  // namespace kinema::msgs
