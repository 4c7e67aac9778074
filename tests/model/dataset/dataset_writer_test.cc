// The data-set writer: layout, formats, statistics, held-out captions, and byte-identical output
// for the same seed whatever the thread count.
#include "model/dataset/dataset_writer.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "model/dataset/captions.h"
#include "model/motion/motion_codec.h"
#include "model/motion/npy.h"

namespace kinema::model {
namespace {

namespace fs = std::filesystem;

std::string Slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> Lines(const fs::path& path) {
  std::ifstream in(path);
  std::vector<std::string> out;
  std::string line;
  while (std::getline(in, line)) out.push_back(line);
  return out;
}

// Every file under `root`, relative path -> bytes.
std::map<std::string, std::string> Tree(const fs::path& root) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    if (entry.is_regular_file())
      files[fs::relative(entry.path(), root).string()] = Slurp(entry.path());
  }
  return files;
}

fs::path Fresh(const std::string& name) {
  const fs::path dir =
      fs::path(::testing::TempDir()) / ("kinema_dataset_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(dir);
  return dir;
}

DatasetConfig SmallConfig() {
  DatasetConfig config;
  config.count = 60;
  config.seed = 77;
  config.val_fraction = 0.1;
  config.test_fraction = 0.15;
  return config;
}

TEST(DatasetWriterTest, SameSeedGivesByteIdenticalFilesForAnyThreadCount) {
  DatasetConfig config = SmallConfig();
  const fs::path a = Fresh("a"), b = Fresh("b"), c = Fresh("c");
  config.threads = 1;
  WriteDataset(a.string(), config);
  config.threads = 2;
  WriteDataset(b.string(), config);
  const auto ta = Tree(a), tb = Tree(b);
  ASSERT_EQ(ta.size(), tb.size());
  for (const auto& [name, bytes] : ta) {
    ASSERT_TRUE(tb.count(name)) << name;
    EXPECT_TRUE(bytes == tb.at(name)) << name << " differs";
  }
  config.seed = 78;
  WriteDataset(c.string(), config);
  EXPECT_NE(Slurp(a / "motions" / "000000.npy"), Slurp(c / "motions" / "000000.npy"));
  for (const fs::path& dir : {a, b, c}) fs::remove_all(dir);
}

TEST(DatasetWriterTest, HumanML3DLayout) {
  DatasetConfig config = SmallConfig();
  const fs::path dir = Fresh("layout");
  int calls = 0;
  const DatasetSummary summary = WriteDataset(dir.string(), config, [&](const DatasetProgress& p) {
    ++calls;
    EXPECT_LE(p.done, p.total);
    EXPECT_EQ(p.total, 60);
  });
  EXPECT_GE(calls, 1);
  EXPECT_EQ(summary.clips, 60);
  // Splits partition the ids.
  std::set<std::string> ids;
  std::map<std::string, std::string> split_of;
  for (const char* split : {"train", "val", "test"}) {
    for (const std::string& id : Lines(dir / (std::string(split) + ".txt"))) {
      EXPECT_TRUE(ids.insert(id).second) << id << " in two splits";
      split_of[id] = split;
    }
  }
  ASSERT_EQ(ids.size(), 60u);
  EXPECT_GT(Lines(dir / "train.txt").size(), 30u);
  EXPECT_FALSE(Lines(dir / "test.txt").empty());
  int two_segment = 0;
  for (const std::string& id : ids) {
    const NpyArray motion = ReadNpy((dir / "motions" / (id + ".npy")).string());
    EXPECT_EQ(motion.dtype, NpyDtype::kFloat32);
    ASSERT_EQ(motion.shape.size(), 2u);
    EXPECT_EQ(motion.shape[1], 272);
    EXPECT_GE(motion.shape[0], 60);   // >= 2 s at 30 fps
    EXPECT_LE(motion.shape[0], 300);  // <= 10 s
    // The features decode (valid 6D rotations, finite values).
    EXPECT_NO_THROW(DecodeSequence(FeaturesFromNpy(motion, id)));
    const std::vector<std::string> texts = Lines(dir / "texts" / (id + ".txt"));
    EXPECT_GE(texts.size(), 3u);
    for (const std::string& line : texts) {
      // caption#tokens#from#to, as HumanML3D's loaders split it.
      std::vector<std::string> fields;
      std::stringstream s(line);
      std::string field;
      while (std::getline(s, field, '#')) fields.push_back(field);
      ASSERT_EQ(fields.size(), 4u) << line;
      EXPECT_EQ(CaptionTokens(fields[0]), fields[1]);
      EXPECT_LE(std::stod(fields[2]),
                std::stod(fields[3]) + (std::stod(fields[3]) == 0.0 ? 1e9 : 0.0));
    }
    if (fs::exists(dir / "segments" / (id + ".json"))) {
      ++two_segment;
      const nlohmann::json j = nlohmann::json::parse(Slurp(dir / "segments" / (id + ".json")));
      ASSERT_EQ(j["segments"].size(), 2u);
      const int switch_frame = j["switch_frame"];
      EXPECT_EQ(j["segments"][1]["begin_frame"], switch_frame);
      EXPECT_EQ(j["segments"][0]["end_frame"], switch_frame);
      EXPECT_EQ(j["frames"], motion.shape[0]);
      const std::vector<std::string> stream = Lines(dir / "stream_texts" / (id + ".txt"));
      ASSERT_EQ(stream.size(), 1u);
      // MotionStreamer: line.split('*')[1].split('#') = [B caption, B tokens, A length].
      const std::string b = stream[0].substr(stream[0].find('*') + 1);
      EXPECT_EQ(b.substr(b.rfind('#') + 1), std::to_string(switch_frame));
    }
  }
  EXPECT_EQ(two_segment, summary.two_segment_clips);
  EXPECT_GT(two_segment, 5);
  // mean/std: float32 [272] over every training frame (oracle: recomputed here).
  const std::vector<double> mean = ReadNpy((dir / "mean.npy").string()).ToDoubles();
  const std::vector<double> stddev = ReadNpy((dir / "std.npy").string()).ToDoubles();
  ASSERT_EQ(mean.size(), 272u);
  ASSERT_EQ(stddev.size(), 272u);
  std::vector<double> sum(272, 0.0), sum2(272, 0.0);
  double n = 0;
  for (const std::string& id : Lines(dir / "train.txt")) {
    const NpyArray motion = ReadNpy((dir / "motions" / (id + ".npy")).string());
    const std::vector<double> x = motion.ToDoubles();
    for (int64_t r = 0; r < motion.shape[0]; ++r) {
      for (int c = 0; c < 272; ++c) {
        sum[c] += x[static_cast<size_t>(r * 272 + c)];
        sum2[c] += x[static_cast<size_t>(r * 272 + c)] * x[static_cast<size_t>(r * 272 + c)];
      }
      ++n;
    }
  }
  // std: one value per feature group, the mean of its dimensions' population std.
  for (const auto& [begin, end] : kFeatureGroups) {
    double group_sd = 0.0;
    for (int c = begin; c < end; ++c) {
      const double m = sum[c] / n;
      EXPECT_NEAR(mean[c], m, 1e-5 + 1e-5 * std::abs(m)) << c;
      group_sd += std::sqrt(std::max(sum2[c] / n - m * m, 0.0)) / (end - begin);
    }
    for (int c = begin; c < end; ++c) {
      EXPECT_NEAR(stddev[c], std::max(group_sd, config.std_floor), 1e-4 * std::max(group_sd, 1e-2))
          << c;
      EXPECT_GE(stddev[c], config.std_floor * 0.999);
    }
  }
  // Held-out captions: test clips only, held-out phrasing only.
  for (const std::string& line : Lines(dir / "heldout_captions.txt")) {
    const std::string id = line.substr(0, line.find('\t'));
    EXPECT_EQ(split_of[id], "test") << line;
  }
  const nlohmann::json meta = nlohmann::json::parse(Slurp(dir / "dataset.json"));
  EXPECT_EQ(meta["version"], kDatasetFormatVersion);
  EXPECT_EQ(meta["seed"], 77);
  EXPECT_EQ(meta["count"], 60);
  EXPECT_EQ(meta["fps"], 30.0);
  EXPECT_EQ(meta["splits"]["train"], Lines(dir / "train.txt").size());
  EXPECT_FALSE(meta["families"].empty());
  // Reading it back.
  const DatasetFileStats stats = MeasureDatasetFiles(dir.string(), 20);
  EXPECT_EQ(stats.clips, 60);
  EXPECT_EQ(stats.measured_clips, 20);
  EXPECT_GE(stats.quality.min_joint_height, -1e-6);
  EXPECT_NE(FormatDatasetStats(stats).find("clips 60"), std::string::npos);
  fs::remove_all(dir);
}

TEST(DatasetWriterTest, NewerOptionsAreRecordedLayeredClipsCountedAndOffAddsNothing) {
  DatasetConfig config = SmallConfig();
  config.count = 24;
  const fs::path plain = Fresh("plain"), layered = Fresh("layered");
  WriteDataset(plain.string(), config);
  const nlohmann::json off = nlohmann::json::parse(Slurp(plain / "dataset.json"));
  EXPECT_FALSE(off.contains("layered_clips"));
  EXPECT_FALSE(off.contains("layers"));
  EXPECT_FALSE(off["settings"].contains("layered_share"));
  for (const char* key : {"three_segment_share", "digits_share", "distance_share"}) {
    EXPECT_FALSE(off["settings"].contains(key)) << key;
  }
  EXPECT_FALSE(off.contains("three_segment_clips"));
  config.clips.layered_share = 0.5;
  config.captions.digits_share = 0.5;
  config.captions.distance_share = 0.25;
  const DatasetSummary summary = WriteDataset(layered.string(), config);
  const nlohmann::json on = nlohmann::json::parse(Slurp(layered / "dataset.json"));
  EXPECT_EQ(on["settings"]["digits_share"], 0.5);
  EXPECT_EQ(on["settings"]["distance_share"], 0.25);
  EXPECT_EQ(on["settings"]["layered_share"], 0.5);
  EXPECT_EQ(on["layered_clips"], summary.layered_clips);
  EXPECT_GT(summary.layered_clips, 5);
  EXPECT_LT(summary.layered_clips, 20);
  int64_t per_action = 0;
  for (const auto& [action, count] : on["layers"].items()) per_action += count.get<int64_t>();
  EXPECT_EQ(per_action, summary.layered_clips);
  EXPECT_NE(FormatDatasetSummary(layered.string(), summary).find(" layered"), std::string::npos);
  // A layered clip's captions name the base motion and the arm action in one sentence.
  int captioned = 0;
  for (int64_t i = 0; i < config.count; ++i) {
    const DatasetClip clip = GenerateDatasetClip(config, i);
    if (!clip.clip.segments[0].layer) continue;
    ++captioned;
    EXPECT_TRUE(clip.segments_json.empty()) << "one segment";
    for (const std::string& line : clip.text_lines) {
      const std::string caption = line.substr(0, line.find('#'));
      const bool joined = caption.find(" while ") != std::string::npos ||
                          caption.find(" and ") != std::string::npos ||
                          caption.find(" raised") != std::string::npos;
      EXPECT_TRUE(joined) << caption;
    }
  }
  EXPECT_EQ(captioned, summary.layered_clips);
  for (const fs::path& dir : {plain, layered}) fs::remove_all(dir);
}

TEST(DatasetWriterTest, ThreeSegmentClipsHaveTheirSpansSwitchesAndStreamLines) {
  DatasetConfig config = SmallConfig();
  config.count = 16;
  config.clips.three_segment_share = 1.0;
  const fs::path dir = Fresh("three");
  const DatasetSummary summary = WriteDataset(dir.string(), config);
  EXPECT_GT(summary.three_segment_clips, 10);
  EXPECT_EQ(summary.three_segment_clips + summary.two_segment_clips, 16);
  EXPECT_NE(FormatDatasetSummary(dir.string(), summary).find(" three-segment"), std::string::npos);
  const nlohmann::json meta = nlohmann::json::parse(Slurp(dir / "dataset.json"));
  EXPECT_EQ(meta["three_segment_clips"], summary.three_segment_clips);
  EXPECT_EQ(meta["settings"]["three_segment_share"], 1.0);
  int three = 0;
  for (int64_t i = 0; i < config.count; ++i) {
    char id_text[32];
    std::snprintf(id_text, sizeof(id_text), "%06lld", static_cast<long long>(i));
    const std::string id = id_text;
    const nlohmann::json j = nlohmann::json::parse(Slurp(dir / "segments" / (id + ".json")));
    if (j["segments"].size() != 3) continue;
    ++three;
    const std::vector<int> switches = j["switch_frames"];
    ASSERT_EQ(switches.size(), 2u);
    EXPECT_EQ(j["switch_frame"], switches[0]);
    for (size_t k = 1; k < 3; ++k) {
      EXPECT_EQ(j["segments"][k]["begin_frame"], switches[k - 1]);
      EXPECT_EQ(j["segments"][k - 1]["end_frame"], switches[k - 1]);
    }
    EXPECT_EQ(j["segments"][2]["end_frame"], j["frames"]);
    // Two captions of the whole clip, then one per segment over its span.
    const std::vector<std::string> texts = Lines(dir / "texts" / (id + ".txt"));
    ASSERT_EQ(texts.size(), 5u);
    for (size_t k = 0; k < 3; ++k) {
      const std::string& line = texts[2 + k];
      const std::string span = line.substr(line.find('#', line.find('#') + 1) + 1);
      char expected[64];
      std::snprintf(expected, sizeof(expected), "%.3f#%.3f",
                    j["segments"][k]["begin_frame"].get<int>() / 30.0,
                    j["segments"][k]["end_frame"].get<int>() / 30.0);
      EXPECT_EQ(span, expected) << line;
      EXPECT_EQ(line.substr(0, line.find('#')), j["segments"][k]["caption"]);
    }
    // One Babel-stream line per switch: the caption before, the caption after, its frame.
    const std::vector<std::string> stream = Lines(dir / "stream_texts" / (id + ".txt"));
    ASSERT_EQ(stream.size(), 2u);
    for (size_t k = 0; k < 2; ++k) {
      EXPECT_EQ(stream[k].substr(0, stream[k].find('*')), j["segments"][k]["caption"]);
      EXPECT_EQ(stream[k].substr(stream[k].rfind('#') + 1), std::to_string(switches[k]));
    }
  }
  EXPECT_EQ(three, summary.three_segment_clips);
  fs::remove_all(dir);
}

TEST(DatasetWriterTest, GeneratedClipMatchesTheWrittenFiles) {
  DatasetConfig config = SmallConfig();
  config.count = 8;
  const fs::path dir = Fresh("match");
  WriteDataset(dir.string(), config);
  for (int64_t i = 0; i < 8; ++i) {
    const DatasetClip clip = GenerateDatasetClip(config, i);
    const std::vector<float> stored =
        ReadNpy((dir / "motions" / (clip.id + ".npy")).string()).ToFloats();
    ASSERT_EQ(stored.size(), static_cast<size_t>(clip.features.size()));
    for (Eigen::Index k = 0; k < clip.features.size(); ++k) {
      ASSERT_EQ(stored[static_cast<size_t>(k)], static_cast<float>(clip.features.data()[k]));
    }
    EXPECT_EQ(Lines(dir / "texts" / (clip.id + ".txt")), clip.text_lines);
    EXPECT_EQ(clip.split, SplitOf(config, i));
  }
  fs::remove_all(dir);
}

TEST(DatasetWriterTest, ASmallerSetOverALargerOneLeavesNoOldClips) {
  DatasetConfig config = SmallConfig();
  const fs::path over = Fresh("over"), fresh = Fresh("fresh");
  config.count = 12;
  WriteDataset(over.string(), config);
  fs::create_directories(over / "notes");  // not ours: must survive
  config.count = 5;
  config.seed = 3;
  WriteDataset(over.string(), config);
  WriteDataset(fresh.string(), config);
  EXPECT_TRUE(fs::is_directory(over / "notes"));
  EXPECT_TRUE(Tree(over) == Tree(fresh)) << "the replaced set differs from a fresh one";
  EXPECT_FALSE(fs::exists(over / "motions" / "000011.npy"));
  for (const fs::path& dir : {over, fresh}) fs::remove_all(dir);
}

TEST(DatasetWriterTest, RefusesANonEmptyFolderThatIsNoDataSet) {
  const fs::path dir = Fresh("foreign");
  fs::create_directories(dir);
  std::ofstream(dir / "thesis.tex") << "keep me\n";
  DatasetConfig config = SmallConfig();
  config.count = 2;
  try {
    WriteDataset(dir.string(), config);
    FAIL() << "wrote into a folder that holds no data set";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("holds no data set"), std::string::npos) << e.what();
  }
  EXPECT_EQ(Slurp(dir / "thesis.tex"), "keep me\n");
  EXPECT_FALSE(fs::exists(dir / "motions"));
  fs::remove_all(dir);
}

TEST(DatasetWriterTest, RejectsBadConfigurations) {
  DatasetConfig config = SmallConfig();
  config.count = 0;
  EXPECT_THROW(WriteDataset(Fresh("bad").string(), config), std::invalid_argument);
  config = SmallConfig();
  config.threads = 0;
  EXPECT_THROW(WriteDataset(Fresh("bad").string(), config), std::invalid_argument);
  config = SmallConfig();
  config.val_fraction = 0.6;
  config.test_fraction = 0.5;
  EXPECT_THROW(WriteDataset(Fresh("bad").string(), config), std::invalid_argument);
  config = SmallConfig();
  config.clips.families = {"walk_forward", "teleport"};
  EXPECT_THROW(WriteDataset(Fresh("bad").string(), config), std::invalid_argument);
  for (double share : {-0.25, 1.25}) {
    config = SmallConfig();
    config.captions.digits_share = share;
    EXPECT_THROW(WriteDataset(Fresh("bad").string(), config), std::invalid_argument);
    config = SmallConfig();
    config.captions.distance_share = share;
    EXPECT_THROW(WriteDataset(Fresh("bad").string(), config), std::invalid_argument);
    config = SmallConfig();
    config.clips.layered_share = share;
    EXPECT_THROW(WriteDataset(Fresh("bad").string(), config), std::invalid_argument);
    config = SmallConfig();
    config.clips.three_segment_share = share;
    EXPECT_THROW(WriteDataset(Fresh("bad").string(), config), std::invalid_argument);
  }
  config = SmallConfig();
  EXPECT_THROW(WriteDataset("/proc/kinema-cannot-write-here", config), std::runtime_error);
  EXPECT_THROW(MeasureDatasetFiles("/nonexistent/folder"), std::runtime_error);
}

}  // namespace
}  // namespace kinema::model
