// Writes a procedural, captioned motion data set in the HumanML3D-272 layout.
//
//   OUT/motions/<id>.npy        float32 [T, 272] features at 30 fps (model/motion/features.h), not
//                               normalised; <id> is the clip index as 6 digits ("000042")
//   OUT/texts/<id>.txt          HumanML3D caption lines "caption#tokens#from#to" (seconds; 0#0 =
//                               the whole clip). One-segment clips: 3 captions of the whole clip.
//                               Two- and three-segment clips: 2 captions of the whole sequence,
//                               then one per segment with its time span (a HumanML3D loader
//                               trains on each segment alone as well)
//   OUT/segments/<id>.json      clips of two or three segments: each segment (family,
//                               parameters, caption, frames, its layer if any) and the switch
//                               frame (the first one); three segments also list "switch_frames"
//   OUT/stream_texts/<id>.txt   clips of two or three segments, MotionStreamer's Babel-stream
//                               line "captionA*captionB#tokensB#switch_frame", one per switch
//                               (the second line of three segments: "captionB*captionC#...")
//   OUT/train.txt, val.txt, test.txt   clip ids, one per line
//   OUT/mean.npy, OUT/std.npy   float32 [272] over every frame of the training split. std is
//                               one value per feature group (root velocity, heading change,
//                               positions, velocities, rotations): the mean of the group's
//                               per-dimension population std, as the published HumanML3D-272
//                               statistics are; floored at DatasetConfig::std_floor. (Per-
//                               dimension std would make a dimension the procedural clips never
//                               move blow up any real motion that does move it.)
//   OUT/heldout_captions.txt    "<id>\t<caption>" for test clips, in held-out phrasings only
//   OUT/dataset.json            format and version, seed, counts per split and family, frames,
//                               hours, the generation settings; with layered clips, their count
//                               and the count per arm action ("layered_clips", "layers"); with
//                               three-segment clips, their count ("three_segment_clips")
//
// Determinism: clip i is generated from Rng::ForStream(seed, i) alone, on whichever thread, and
// the statistics are reduced in clip order, so the same seed, count and settings give
// byte-identical files for any thread count (on one platform: see model/dataset/portable_random.h).
#pragma once

#include <cstdint>
#include <cstdio>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "model/dataset/captions.h"
#include "model/dataset/clip.h"
#include "model/dataset/motion_quality.h"
#include "model/dataset/realism_report.h"
#include "model/motion/features.h"

namespace kinema::model {

inline constexpr int kDatasetFormatVersion = 1;

struct DatasetConfig {
  int64_t count = 1000;  // clips
  uint64_t seed = 1;
  int threads = 2;              // worker threads (>= 1)
  ClipSamplerConfig clips;      // durations, families, share of two-segment clips
  double val_fraction = 0.05;   // share of clips in val.txt
  double test_fraction = 0.05;  // share of clips in test.txt
  int captions_per_clip = 3;    // whole-clip captions in texts/<id>.txt
  CaptionOptions captions;      // shares of the captions with digits, with distances
  int heldout_captions = 2;     // held-out captions per test clip
  double std_floor = 1e-4;      // lower bound of std.npy entries
};

// [begin, end) of the feature groups that share one std (model/motion/features.h layout).
inline constexpr std::pair<int, int> kFeatureGroups[] = {
    {kRootVelocityOffset, kHeadingChangeOffset},
    {kHeadingChangeOffset, kPositionOffset},
    {kPositionOffset, kVelocityOffset},
    {kVelocityOffset, kRotationOffset},
    {kRotationOffset, kFeatureDim}};

enum class Split { kTrain, kVal, kTest };

// One clip of the data set, in memory.
struct DatasetClip {
  int64_t index = 0;
  std::string id;  // "000042"
  Split split = Split::kTrain;
  SynthesizedClip clip;
  FeatureMatrix features;                 // [T, 272] = EncodeSequence(clip.poses)
  std::vector<std::string> text_lines;    // texts/<id>.txt
  std::vector<std::string> heldout;       // held-out captions (test clips only)
  std::string segments_json;              // empty for one-segment clips
  std::vector<std::string> stream_lines;  // one per switch; none for one-segment clips
};

// Clip `index` exactly as WriteDataset writes it (nothing touches the disk).
DatasetClip GenerateDatasetClip(const DatasetConfig& config, int64_t index);

// The split of clip `index` (a hash of seed and index against the fractions).
Split SplitOf(const DatasetConfig& config, int64_t index);

struct DatasetProgress {
  int64_t done = 0;
  int64_t total = 0;
  int64_t frames = 0;
  double seconds = 0.0;  // wall time so far
};

// A progress callback printing one line to `stream`: rewritten in place ("\r") when the stream is
// a terminal, a new line every ~10 % otherwise: clips done, clips/s, hours of motion, ETA.
std::function<void(const DatasetProgress&)> ProgressPrinter(std::FILE* stream);

struct DatasetSummary {
  int64_t clips = 0;
  int64_t frames = 0;
  int64_t two_segment_clips = 0;
  int64_t three_segment_clips = 0;
  int64_t layered_clips = 0;                     // clips with an arm action layered over them
  std::map<std::string, int64_t> split_counts;   // "train", "val", "test"
  std::map<std::string, int64_t> family_counts;  // segments per family (a layered one's base)
  std::map<std::string, int64_t> layer_counts;   // layered segments per arm action
  double seconds = 0.0;                          // wall time
};

// Generates config.count clips into `directory`: created if missing; a data set already there
// (a folder with dataset.json) is replaced, its layout files removed first; any other non-empty
// folder is refused with std::runtime_error. `progress` (may be empty) is called from the calling
// thread about four times a second and once at the end. Throws std::invalid_argument for a bad
// config and std::runtime_error (naming the path) when a file cannot be written; a failure in a
// worker is re-thrown on the calling thread after the workers stop.
DatasetSummary WriteDataset(const std::string& directory, const DatasetConfig& config,
                            const std::function<void(const DatasetProgress&)>& progress = {});

// The line kinema_dataset generate prints: the folder, clips, hours of motion, time taken.
std::string FormatDatasetSummary(const std::string& directory, const DatasetSummary& summary);

// What a written data set holds, read back from its files: clip count and durations from the
// split lists and motions, and kinematic checks of the decoded features (no contact labels are
// stored, so sliding is the label-free near-floor measure).
struct DatasetFileStats {
  int64_t clips = 0;
  int64_t frames = 0;
  int64_t measured_clips = 0;  // clips decoded for the kinematic checks
  std::map<std::string, int64_t> split_counts;
  Distribution seconds;      // clip durations, s
  KinematicQuality quality;  // over the measured clips
  std::string dataset_json;  // OUT/dataset.json as written
};

// Reads `directory` (as WriteDataset left it) and decodes up to `max_clips` motions, evenly spread
// over the ids. Throws std::runtime_error naming a missing or unreadable file.
DatasetFileStats MeasureDatasetFiles(const std::string& directory, int64_t max_clips = 500);

// A human-readable summary.
std::string FormatDatasetStats(const DatasetFileStats& stats);

}  // namespace kinema::model
