#include "model/dataset/dataset_writer.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <utility>

#include "model/dataset/captions.h"
#include "model/motion/motion_codec.h"
#include "model/motion/npy.h"
#include "msgs/clock.h"

namespace kinema::model {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

const char* SideName(Side s) {
  return s == Side::kLeft ? "left" : s == Side::kRight ? "right" : "both";
}
const char* DirectionName(TravelDirection d) {
  switch (d) {
    case TravelDirection::kForward:
      return "forward";
    case TravelDirection::kBackward:
      return "backward";
    case TravelDirection::kLeft:
      return "left";
    case TravelDirection::kRight:
      return "right";
  }
  return "?";
}

json ParamsJson(const IdleParams& p) {
  return {{"duration", p.duration},
          {"sway_amplitude", p.sway_amplitude},
          {"sway_period", p.sway_period},
          {"look_amplitude", p.look_amplitude},
          {"look_period", p.look_period},
          {"breathing", p.breathing},
          {"phase", p.phase}};
}

json ParamsJson(const LocomotionParams& p) {
  static const char* kGaits[] = {"walk", "jog", "run"};
  static const char* kPaths[] = {"straight", "curve", "circle"};
  return {{"gait", kGaits[static_cast<int>(p.gait)]},
          {"direction", DirectionName(p.direction)},
          {"path", kPaths[static_cast<int>(p.path)]},
          {"speed", p.speed},
          {"cadence", p.cadence},
          {"stride_scale", p.stride_scale},
          {"turn_rate", p.turn_rate},
          {"step_width", p.step_width},
          {"arm_swing", p.arm_swing},
          {"lean", p.lean},
          {"bounce", p.bounce},
          {"duration", p.duration},
          {"start_moving", p.start_moving},
          {"stop_at_end", p.stop_at_end}};
}

json ParamsJson(const TurnParams& p) {
  return {{"angle", p.angle}, {"duration", p.duration}, {"spin", p.spin}, {"lead_in", p.lead_in}};
}

json ParamsJson(const JumpParams& p) {
  return {{"count", p.count},
          {"distance", p.distance},
          {"direction", p.direction},
          {"height", p.height},
          {"crouch_depth", p.crouch_depth},
          {"landing_depth", p.landing_depth},
          {"turn", p.turn},
          {"rest", p.rest},
          {"tempo", p.tempo},
          {"arm_swing", p.arm_swing},
          {"lead_in", p.lead_in}};
}

json ParamsJson(const SquatParams& p) {
  return {{"count", p.count},
          {"depth", p.depth},
          {"down_time", p.down_time},
          {"hold", p.hold},
          {"up_time", p.up_time},
          {"rest", p.rest},
          {"arms_forward", p.arms_forward},
          {"lead_in", p.lead_in}};
}

json ParamsJson(const CrouchParams& p) {
  return {{"depth", p.depth},     {"down_time", p.down_time},           {"hold", p.hold},
          {"up_time", p.up_time}, {"hands_on_knees", p.hands_on_knees}, {"lead_in", p.lead_in}};
}

json ParamsJson(const WaveParams& p) {
  return {{"hand", SideName(p.hand)}, {"waves", p.waves},       {"frequency", p.frequency},
          {"amplitude", p.amplitude}, {"overhead", p.overhead}, {"raise_time", p.raise_time},
          {"lead_in", p.lead_in}};
}

json ParamsJson(const RaiseArmsParams& p) {
  static const char* kStyles[] = {"forward", "sideways", "overhead"};
  return {{"arms", SideName(p.arms)}, {"style", kStyles[static_cast<int>(p.style)]},
          {"count", p.count},         {"raise_time", p.raise_time},
          {"hold", p.hold},           {"lower_time", p.lower_time},
          {"lead_in", p.lead_in}};
}

json ParamsJson(const ReachParams& p) {
  return {{"hand", SideName(p.hand)},     {"height", p.height},
          {"distance", p.distance},       {"lean", p.lean},
          {"reach_time", p.reach_time},   {"hold", p.hold},
          {"return_time", p.return_time}, {"lead_in", p.lead_in}};
}

json ParamsJson(const KickParams& p) {
  return {{"leg", SideName(p.leg)}, {"count", p.count}, {"height", p.height},
          {"speed", p.speed},       {"rest", p.rest},   {"lead_in", p.lead_in}};
}

json ParamsJson(const PunchParams& p) {
  return {{"hand", SideName(p.hand)},
          {"count", p.count},
          {"interval", p.interval},
          {"height", p.height},
          {"lead_in", p.lead_in}};
}

json ParamsJson(const ClapParams& p) {
  return {{"count", p.count},
          {"frequency", p.frequency},
          {"overhead", p.overhead},
          {"lead_in", p.lead_in}};
}

json ParamsJson(const SidestepParams& p) {
  return {{"direction", DirectionName(p.direction)},
          {"count", p.count},
          {"step_length", p.step_length},
          {"step_time", p.step_time},
          {"lead_in", p.lead_in}};
}

// Every field of the parameters, by name.
json ParamsJson(const MotionParams& params) {
  return std::visit([](const auto& p) { return ParamsJson(p); }, params);
}

// What the captions of segment `k` of a synthesized clip describe: its parameters, its layer,
// the distance its root travels and its steps.
CaptionedSegment CaptionedOf(const SynthesizedClip& clip, size_t k) {
  const SynthesizedSegment& segment = clip.segments[k];
  CaptionedSegment out{segment.params};
  if (segment.layer) out.layer = segment.layer->params;
  out.distance = SegmentRootDistance(clip, k);
  out.steps = SegmentFootLandings(clip, k);
  return out;
}

std::string IdOf(int64_t index) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%06lld", static_cast<long long>(index));
  return buffer;
}

// A time of a caption line, s, as HumanML3D writes it ("2.500").
std::string TimeField(double s) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.3f", s);
  return buffer;
}

std::string TextLine(const std::string& caption, double from, double to) {
  return caption + "#" + CaptionTokens(caption) + "#" + TimeField(from) + "#" + TimeField(to);
}

void WriteText(const fs::path& path, const std::vector<std::string>& lines) {
  std::ofstream out(path, std::ios::binary);
  for (const std::string& line : lines) out << line << '\n';
  if (!out) throw std::runtime_error(path.string() + ": cannot write");
}

void WriteString(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) throw std::runtime_error(path.string() + ": cannot write");
}

// Per-dimension count, mean and sum of squared deviations (Welford / Chan et al.).
struct Moments {
  int64_t n = 0;
  std::vector<double> mean, m2;
  void Add(const FeatureMatrix& x) {
    mean.assign(kFeatureDim, 0.0);
    m2.assign(kFeatureDim, 0.0);
    for (Eigen::Index i = 0; i < x.rows(); ++i) {
      ++n;
      for (int c = 0; c < kFeatureDim; ++c) {
        const double delta = x(i, c) - mean[c];
        mean[c] += delta / static_cast<double>(n);
        m2[c] += delta * (x(i, c) - mean[c]);
      }
    }
  }
  void Merge(const Moments& o) {
    if (o.n == 0) return;
    if (n == 0) {
      *this = o;
      return;
    }
    const double total = static_cast<double>(n + o.n);
    for (int c = 0; c < kFeatureDim; ++c) {
      const double delta = o.mean[c] - mean[c];
      mean[c] += delta * static_cast<double>(o.n) / total;
      m2[c] += o.m2[c] + delta * delta * static_cast<double>(n) * static_cast<double>(o.n) / total;
    }
    n += o.n;
  }
};

void Validate(const DatasetConfig& c) {
  if (c.count < 1) {
    throw std::invalid_argument("dataset: count must be >= 1, got " + std::to_string(c.count));
  }
  if (c.threads < 1 || c.threads > 256) {
    throw std::invalid_argument("dataset: threads must be in [1, 256], got " +
                                std::to_string(c.threads));
  }
  if (!(c.val_fraction >= 0.0 && c.test_fraction >= 0.0 &&
        c.val_fraction + c.test_fraction < 1.0)) {
    throw std::invalid_argument("dataset: val_fraction + test_fraction must be in [0, 1)");
  }
  if (c.captions_per_clip < 1) {
    throw std::invalid_argument("dataset: captions_per_clip must be >= 1");
  }
  if (!(c.std_floor > 0.0)) throw std::invalid_argument("dataset: std_floor must be > 0");
  for (const auto& [name, share] :
       {std::pair<const char*, double>{"digits_share", c.captions.digits_share},
        {"distance_share", c.captions.distance_share}}) {
    if (!(share >= 0.0 && share <= 1.0)) {
      throw std::invalid_argument(std::string("dataset: captions.") + name +
                                  " must be in [0, 1], got " + std::to_string(share));
    }
  }
}

constexpr const char* kLayoutFolders[] = {"motions", "texts", "segments", "stream_texts"};
constexpr const char* kLayoutFiles[] = {"train.txt",   "val.txt", "test.txt",
                                        "mean.npy",    "std.npy", "heldout_captions.txt",
                                        "dataset.json"};

// A data set written over a larger or different one must not keep the old clips, or the folder
// would no longer be what this seed gives. Only our own layout is removed, and only when
// dataset.json marks the folder as a data set; any other non-empty folder is refused.
void RemovePreviousDataset(const fs::path& root) {
  std::error_code error;
  if (!fs::exists(root, error) || fs::is_empty(root, error)) return;
  if (!fs::is_directory(root, error)) {
    throw std::runtime_error(root.string() + ": exists and is not a folder");
  }
  if (!fs::exists(root / "dataset.json", error)) {
    throw std::runtime_error(root.string() +
                             ": folder is not empty and holds no data set (no dataset.json); "
                             "choose an empty or new folder");
  }
  std::vector<fs::path> old;
  for (const char* sub : kLayoutFolders) old.push_back(root / sub);
  for (const char* file : kLayoutFiles) old.push_back(root / file);
  for (const fs::path& path : old) {
    fs::remove_all(path, error);
    if (error) throw std::runtime_error(path.string() + ": cannot remove: " + error.message());
  }
}

const char* SplitName(Split s) {
  return s == Split::kTrain ? "train" : s == Split::kVal ? "val" : "test";
}

// Creates the layout's folders in `root`, after removing a previous data set's files.
void PrepareFolder(const fs::path& root) {
  RemovePreviousDataset(root);
  for (const char* sub : kLayoutFolders) {
    std::error_code error;
    fs::create_directories(root / sub, error);
    if (error) {
      throw std::runtime_error((root / sub).string() + ": cannot create: " + error.message());
    }
  }
}

// What the reductions need of one clip, kept from its worker until every clip is written.
struct ClipRecord {
  Moments moments;  // of the stored features; training clips only
  Split split = Split::kTrain;
  int64_t frames = 0;
  std::vector<std::string> families;  // per segment
  std::vector<std::string> layers;    // the arm actions layered over segments
  std::vector<std::string> heldout;   // held-out captions
};

// The features as motions/<id>.npy stores them: float32, row-major [T * 272].
std::vector<float> StoredFeatures(const FeatureMatrix& features) {
  std::vector<float> data(static_cast<size_t>(features.rows()) * kFeatureDim);
  for (Eigen::Index r = 0; r < features.rows(); ++r) {
    for (int c = 0; c < kFeatureDim; ++c) {
      data[static_cast<size_t>(r) * kFeatureDim + c] = static_cast<float>(features(r, c));
    }
  }
  return data;
}

// Writes the files of one clip and returns its record.
ClipRecord WriteClip(const fs::path& root, const DatasetClip& clip) {
  const int64_t t = clip.features.rows();
  const std::vector<float> data = StoredFeatures(clip.features);
  WriteNpy((root / "motions" / (clip.id + ".npy")).string(), {t, kFeatureDim}, data);
  WriteText(root / "texts" / (clip.id + ".txt"), clip.text_lines);
  if (!clip.segments_json.empty()) {
    WriteString(root / "segments" / (clip.id + ".json"), clip.segments_json);
    WriteText(root / "stream_texts" / (clip.id + ".txt"), clip.stream_lines);
  }
  ClipRecord record;
  if (clip.split == Split::kTrain) {
    // Statistics of what is stored: the float32 values.
    FeatureMatrix stored(t, kFeatureDim);
    for (Eigen::Index r = 0; r < t; ++r) {
      for (int c = 0; c < kFeatureDim; ++c) {
        stored(r, c) = data[static_cast<size_t>(r) * kFeatureDim + c];
      }
    }
    record.moments.Add(stored);
  }
  record.split = clip.split;
  record.frames = t;
  for (const auto& segment : clip.clip.segments) {
    record.families.push_back(segment.family);
    if (segment.layer) record.layers.push_back(segment.layer->family);
  }
  record.heldout = clip.heldout;
  return record;
}

// Generates and writes clips [0, config.count) on config.threads workers, calling `progress`
// (may be empty) from this thread about four times a second. A worker's exception stops the
// others and is re-thrown here once they have stopped.
std::vector<ClipRecord> WriteClips(const fs::path& root, const DatasetConfig& config,
                                   const std::function<void(const DatasetProgress&)>& progress,
                                   std::chrono::steady_clock::time_point start) {
  const int64_t n = config.count;
  std::vector<ClipRecord> records(static_cast<size_t>(n));
  std::atomic<int64_t> next{0}, done{0}, frame_total{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  const auto worker = [&]() {
    try {
      for (int64_t i = next++; i < n && !failed; i = next++) {
        ClipRecord& record = records[static_cast<size_t>(i)];
        record = WriteClip(root, GenerateDatasetClip(config, i));
        frame_total += record.frames;
        ++done;
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
      failed = true;
    }
  };
  std::vector<std::thread> threads;
  for (int t = 0; t < config.threads; ++t) threads.emplace_back(worker);
  for (int tick = 1; done < n && !failed; ++tick) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (progress && tick % 5 == 0 && done < n) {
      progress({done.load(), n, frame_total.load(), msgs::SecondsSince(start)});
    }
  }
  for (std::thread& t : threads) t.join();
  if (error) std::rethrow_exception(error);
  return records;
}

// The records reduced in clip order, so that the result does not depend on the thread count.
struct Reduction {
  Moments train;  // over every frame of the training split
  DatasetSummary summary;
  std::map<std::string, std::vector<std::string>> split_ids;  // "train", "val", "test"
  std::vector<std::string> heldout_lines;                     // "<id>\t<caption>"
};

Reduction ReduceInClipOrder(const std::vector<ClipRecord>& records) {
  Reduction out;
  for (size_t k = 0; k < records.size(); ++k) {
    const ClipRecord& record = records[k];
    out.train.Merge(record.moments);
    const std::string id = IdOf(static_cast<int64_t>(k));
    out.split_ids[SplitName(record.split)].push_back(id);
    out.summary.frames += record.frames;
    out.summary.two_segment_clips += record.families.size() == 2;
    out.summary.three_segment_clips += record.families.size() == 3;
    for (const std::string& family : record.families) ++out.summary.family_counts[family];
    out.summary.layered_clips += !record.layers.empty();
    for (const std::string& layer : record.layers) ++out.summary.layer_counts[layer];
    for (const std::string& caption : record.heldout) {
      out.heldout_lines.push_back(id + "\t" + caption);
    }
  }
  out.summary.clips = static_cast<int64_t>(records.size());
  return out;
}

// Writes train.txt, val.txt and test.txt and counts them into the summary, and
// heldout_captions.txt.
void WriteSplitLists(const fs::path& root, Reduction* reduction) {
  for (const char* name : {"train", "val", "test"}) {
    WriteText(root / (std::string(name) + ".txt"), reduction->split_ids[name]);
    reduction->summary.split_counts[name] = static_cast<int64_t>(reduction->split_ids[name].size());
  }
  WriteText(root / "heldout_captions.txt", reduction->heldout_lines);
}

// Writes mean.npy and std.npy: the per-dimension mean, and per feature group the mean of the
// per-dimension population std, floored at `std_floor` (0 and 1 when there is no training frame).
void WriteStatistics(const fs::path& root, const Moments& train, double std_floor) {
  std::vector<float> mean(kFeatureDim, 0.0f), stddev(kFeatureDim, 1.0f);
  for (const auto& [begin, end] : kFeatureGroups) {
    if (train.n == 0) break;
    double group_std = 0.0;
    for (int c = begin; c < end; ++c) {
      mean[c] = static_cast<float>(train.mean[c]);
      group_std += std::sqrt(train.m2[c] / static_cast<double>(train.n)) / (end - begin);
    }
    for (int c = begin; c < end; ++c) {
      stddev[c] = static_cast<float>(std::max(group_std, std_floor));
    }
  }
  WriteNpy((root / "mean.npy").string(), {kFeatureDim}, mean);
  WriteNpy((root / "std.npy").string(), {kFeatureDim}, stddev);
}

// dataset.json: the format, the counts and the settings the data set was generated with.
json DatasetMetadata(const DatasetConfig& config, const DatasetSummary& summary,
                     int64_t train_frames) {
  json meta;
  meta["format"] = "kinema-procedural-humanml3d-272";
  meta["version"] = kDatasetFormatVersion;
  meta["seed"] = config.seed;
  meta["count"] = config.count;
  meta["fps"] = kSynthesisFps;
  meta["feature_dim"] = kFeatureDim;
  meta["frames"] = summary.frames;
  meta["hours"] = static_cast<double>(summary.frames) / kSynthesisFps / 3600.0;
  meta["two_segment_clips"] = summary.two_segment_clips;
  meta["splits"] = summary.split_counts;
  meta["families"] = summary.family_counts;
  meta["train_frames_for_statistics"] = train_frames;
  meta["std_floor"] = config.std_floor;
  meta["std"] = "mean of the per-dimension population std over each feature group";
  meta["settings"] = {{"min_seconds", config.clips.min_seconds},
                      {"max_seconds", config.clips.max_seconds},
                      {"two_segment_fraction", config.clips.two_segment_fraction},
                      {"follow_locomotion_share", config.clips.follow_locomotion_share},
                      {"follow_locomotion_families", config.clips.follow_locomotion_families},
                      {"follow_moving_share", config.clips.follow_moving_share},
                      {"transition_seconds", config.clips.transition_seconds},
                      {"families", config.clips.families},
                      {"val_fraction", config.val_fraction},
                      {"test_fraction", config.test_fraction},
                      {"captions_per_clip", config.captions_per_clip},
                      {"heldout_captions", config.heldout_captions}};
  // Only when set: a data set drawn with the registry's weights keeps the metadata it had.
  if (!config.clips.family_weights.empty()) {
    meta["settings"]["family_weights"] = config.clips.family_weights;
  }
  // Likewise the newer options: absent when off.
  if (config.clips.layered_share > 0.0) {
    meta["settings"]["layered_share"] = config.clips.layered_share;
    meta["layered_clips"] = summary.layered_clips;
    meta["layers"] = summary.layer_counts;
  }
  if (config.captions.digits_share > 0.0) {
    meta["settings"]["digits_share"] = config.captions.digits_share;
  }
  if (config.captions.distance_share > 0.0) {
    meta["settings"]["distance_share"] = config.captions.distance_share;
  }
  if (config.clips.three_segment_share > 0.0) {
    meta["settings"]["three_segment_share"] = config.clips.three_segment_share;
    meta["three_segment_clips"] = summary.three_segment_clips;
  }
  return meta;
}

}  // namespace

std::function<void(const DatasetProgress&)> ProgressPrinter(std::FILE* stream) {
  const bool tty = isatty(fileno(stream)) != 0;
  auto last_decile = std::make_shared<int>(-1);
  return [stream, tty, last_decile](const DatasetProgress& p) {
    const double rate = p.seconds > 0.0 ? p.done / p.seconds : 0.0;
    const double eta = rate > 0.0 ? (p.total - p.done) / rate : 0.0;
    const int decile = static_cast<int>(10 * p.done / std::max<int64_t>(p.total, 1));
    if (!tty && decile == *last_decile && p.done != p.total) return;
    *last_decile = decile;
    std::fprintf(stream, "%s%lld/%lld clips (%.0f%%)  %.1f clips/s  %.2f h of motion  ETA %.0f s%s",
                 tty ? "\r" : "", static_cast<long long>(p.done), static_cast<long long>(p.total),
                 100.0 * p.done / std::max<int64_t>(p.total, 1), rate,
                 p.frames / kSynthesisFps / 3600.0, eta, tty && p.done != p.total ? "   " : "\n");
    std::fflush(stream);
  };
}

Split SplitOf(const DatasetConfig& config, int64_t index) {
  const uint64_t h = Rng::SplitMix64(Rng::SplitMix64(config.seed) ^
                                     (static_cast<uint64_t>(index) * 0x9E3779B97F4A7C15ull));
  const double u = static_cast<double>(h >> 11) * 0x1.0p-53;
  if (u < config.test_fraction) return Split::kTest;
  if (u < config.test_fraction + config.val_fraction) return Split::kVal;
  return Split::kTrain;
}

DatasetClip GenerateDatasetClip(const DatasetConfig& config, int64_t index) {
  DatasetClip out;
  out.index = index;
  out.id = IdOf(index);
  out.split = SplitOf(config, index);
  Rng rng = Rng::ForStream(config.seed, static_cast<uint64_t>(index));
  const ClipSpec spec = SampleClipSpec(rng, config.clips);
  out.clip = SynthesizeClip(spec);
  out.features = EncodeSequence(out.clip.poses);
  const double fps = out.clip.fps;
  const auto& segments = out.clip.segments;
  if (segments.size() == 1) {
    const CaptionedSegment captioned = CaptionedOf(out.clip, 0);
    for (const std::string& caption : DistinctCaptions(captioned, rng, CaptionPool::kTraining,
                                                       config.captions_per_clip, config.captions)) {
      out.text_lines.push_back(TextLine(caption, 0.0, 0.0));
    }
    if (out.split == Split::kTest) {
      out.heldout = DistinctCaptions(captioned, rng, CaptionPool::kHeldOut, config.heldout_captions,
                                     config.captions);
    }
    return out;
  }
  std::vector<CaptionedSegment> captioned;
  for (size_t k = 0; k < segments.size(); ++k) captioned.push_back(CaptionedOf(out.clip, k));
  const int whole = std::max(1, config.captions_per_clip - 1);
  for (int k = 0; k < whole; ++k) {
    out.text_lines.push_back(TextLine(
        CaptionSequence(captioned, rng, CaptionPool::kTraining, config.captions), 0.0, 0.0));
  }
  std::vector<std::string> captions;
  for (const CaptionedSegment& segment : captioned) {
    captions.push_back(CaptionSegment(segment, rng, CaptionPool::kTraining, config.captions));
  }
  for (size_t k = 0; k < segments.size(); ++k) {
    out.text_lines.push_back(
        TextLine(captions[k], segments[k].begin_frame / fps, segments[k].end_frame / fps));
  }
  for (size_t k = 1; k < segments.size(); ++k) {
    out.stream_lines.push_back(captions[k - 1] + "*" + captions[k] + "#" +
                               CaptionTokens(captions[k]) + "#" +
                               std::to_string(segments[k].begin_frame));
  }
  json j;
  j["id"] = out.id;
  j["fps"] = fps;
  j["frames"] = static_cast<int64_t>(out.clip.poses.size());
  j["switch_frame"] = out.clip.switch_frame;
  if (segments.size() > 2) j["switch_frames"] = out.clip.switch_frames;
  j["transition_seconds"] = spec.transition_seconds;
  for (size_t k = 0; k < segments.size(); ++k) {
    json segment = {{"family", segments[k].family},
                    {"caption", captions[k]},
                    {"begin_frame", segments[k].begin_frame},
                    {"end_frame", segments[k].end_frame},
                    {"params", ParamsJson(segments[k].params)}};
    if (segments[k].layer) {
      segment["layer"] = {{"family", segments[k].layer->family},
                          {"params", ParamsJson(segments[k].layer->params)}};
    }
    j["segments"].push_back(segment);
  }
  out.segments_json = j.dump(2) + "\n";
  if (out.split == Split::kTest) {
    for (int k = 0; k < config.heldout_captions; ++k) {
      out.heldout.push_back(
          CaptionSequence(captioned, rng, CaptionPool::kHeldOut, config.captions));
    }
  }
  return out;
}

DatasetSummary WriteDataset(const std::string& directory, const DatasetConfig& config,
                            const std::function<void(const DatasetProgress&)>& progress) {
  Validate(config);
  {
    // Fails early on a bad family name or duration range.
    Rng probe(0);
    SampleClipSpec(probe, config.clips);
  }
  const fs::path root(directory);
  PrepareFolder(root);
  const auto start = std::chrono::steady_clock::now();
  Reduction reduction = ReduceInClipOrder(WriteClips(root, config, progress, start));
  WriteSplitLists(root, &reduction);
  WriteStatistics(root, reduction.train, config.std_floor);
  const DatasetSummary& summary = reduction.summary;
  WriteString(root / "dataset.json",
              DatasetMetadata(config, summary, reduction.train.n).dump(2) + "\n");
  reduction.summary.seconds = msgs::SecondsSince(start);
  if (progress) progress({summary.clips, summary.clips, summary.frames, summary.seconds});
  return reduction.summary;
}

DatasetFileStats MeasureDatasetFiles(const std::string& directory, int64_t max_clips) {
  const fs::path root(directory);
  DatasetFileStats stats;
  std::vector<std::string> ids;
  for (const char* name : {"train", "val", "test"}) {
    const fs::path path = root / (std::string(name) + ".txt");
    std::ifstream in(path);
    if (!in) throw std::runtime_error(path.string() + ": cannot read (not a data set folder?)");
    std::string id;
    while (std::getline(in, id)) {
      if (id.empty()) continue;
      ids.push_back(id);
      ++stats.split_counts[name];
    }
  }
  std::sort(ids.begin(), ids.end());
  {
    std::ifstream in(root / "dataset.json");
    std::ostringstream text;
    text << in.rdbuf();
    stats.dataset_json = text.str();
  }
  stats.clips = static_cast<int64_t>(ids.size());
  std::vector<double> seconds;
  const int64_t stride = std::max<int64_t>(1, stats.clips / std::max<int64_t>(max_clips, 1));
  for (size_t k = 0; k < ids.size(); ++k) {
    const std::string path = (root / "motions" / (ids[k] + ".npy")).string();
    const NpyArray array = ReadNpy(path);
    if (array.shape.size() != 2) throw std::runtime_error(path + ": expected a [T, 272] array");
    stats.frames += array.shape[0];
    seconds.push_back(static_cast<double>(array.shape[0]) / kSynthesisFps);
    if (static_cast<int64_t>(k) % stride != 0 || stats.measured_clips >= max_clips) continue;
    const std::vector<SmplPose> poses = DecodeSequence(FeaturesFromNpy(array, path));
    stats.quality.Merge(MeasureKinematics(poses, {}, MeasureSkeleton(poses[0]), kSynthesisFps));
    ++stats.measured_clips;
  }
  stats.seconds = Summarize(seconds);
  return stats;
}

std::string FormatDatasetStats(const DatasetFileStats& s) {
  std::ostringstream out;
  char line[256];
  std::snprintf(
      line, sizeof(line), "clips %lld (train %lld, val %lld, test %lld), %.2f h\n",
      static_cast<long long>(s.clips),
      static_cast<long long>(s.split_counts.count("train") ? s.split_counts.at("train") : 0),
      static_cast<long long>(s.split_counts.count("val") ? s.split_counts.at("val") : 0),
      static_cast<long long>(s.split_counts.count("test") ? s.split_counts.at("test") : 0),
      static_cast<double>(s.frames) / kSynthesisFps / 3600.0);
  out << line;
  std::snprintf(line, sizeof(line),
                "clip duration: mean %.2f s, min %.2f s, median %.2f s, max %.2f s\n",
                s.seconds.mean, s.seconds.min, s.seconds.median, s.seconds.max);
  out << line;
  const KinematicQuality& q = s.quality;
  std::snprintf(line, sizeof(line),
                "decoded %lld clips: lowest joint %.4f m, max joint speed %.2f m/s, max joint "
                "acceleration %.1f m/s^2, max local angular speed %.1f rad/s\n",
                static_cast<long long>(s.measured_clips), q.min_joint_height, q.max_joint_speed,
                q.max_joint_acceleration, q.max_angular_speed);
  out << line;
  std::snprintf(line, sizeof(line),
                "joint ranges: %lld knee, %lld elbow, %lld other violations; toe joints near the "
                "floor slide %.4f m/s on average\n",
                static_cast<long long>(q.knee_violations),
                static_cast<long long>(q.elbow_violations),
                static_cast<long long>(q.range_violations), q.mean_near_floor_sliding());
  out << line;
  if (!s.dataset_json.empty()) out << "dataset.json:\n" << s.dataset_json;
  return out.str();
}

std::string FormatDatasetSummary(const std::string& directory, const DatasetSummary& s) {
  std::string kinds = std::to_string(s.two_segment_clips) + " two-segment";
  if (s.three_segment_clips > 0) {
    kinds += ", " + std::to_string(s.three_segment_clips) + " three-segment";
  }
  if (s.layered_clips > 0) kinds += ", " + std::to_string(s.layered_clips) + " layered";
  char line[512];
  std::snprintf(line, sizeof(line),
                "%s: %lld clips (%s), %.2f h of motion in %.1f s (%.1f clips/s)", directory.c_str(),
                static_cast<long long>(s.clips), kinds.c_str(), s.frames / 30.0 / 3600.0, s.seconds,
                s.clips / s.seconds);
  return line;
}

}  // namespace kinema::model
