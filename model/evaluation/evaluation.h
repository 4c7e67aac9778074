// Evaluation of a trained MotionStreamer (kinema_evaluate): what the default model can do, in
// numbers a reader can check against the default model's targets (model/README.md,
// "kinema_evaluate").
//
//  * TAE reconstruction: MPJPE (mm) of encode -> decode on held-out data-set clips (the test
//    split, never trained on) and on real clips (e.g. ../shared/data/*_272.npy, recorded at 60
//    fps and resampled to the model's 30; the trainers never see them).
//  * Prompt following: for each probed family, captions no training caption uses — half from the
//    held-out phrasing pool (model/dataset/captions.h: verbs and constructions absent from
//    training), half training verb phrases under the held-out subjects — several seeds each; a
//    kinematic probe on the generated motion decides success.
//  * Streaming continuation: "walk forward" then (appended) "turn left": both behaviours in
//    order, and the peak joint speed across the switch compared with the rest of the stream.
//  * Stop rate: how many single-prompt generations end via the end latent before the block size.
//  * Foot sliding of generated walks near the floor (cm/s), beside the same measure on walks
//    from the data set's generator.
//  * Speed: ms per latent and the real-time factor at 1 and 2 threads.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "model/evaluation/probes.h"

namespace kinema::model {

class MotionStreamer;

struct EvaluationOptions {
  std::string dataset;                  // kinema_dataset folder: test split, training statistics
  std::vector<std::string> real_clips;  // .npy [T, 272] de-normalised features
  double real_clip_fps = 60.0;  // their frame rate (../shared/data's clips: 60); resampled to 30
  // The TAE is measured on each real clip from this fraction of it on: the part a decoder tuned
  // with kinema_train decoder --real-train-fraction did not see (0: the whole clip).
  double real_clip_from = 0.0;
  int tae_clips = 200;  // held-out clips for the TAE (the first N of test.txt)
  int captions_per_family = 20;
  int seeds_per_caption = 5;
  int continuation_streams = 10;
  int max_latents = 0;  // latents per prompt before a generation is cut; 0: the block size - 1
  int sliding_reference_clips = 200;  // generator walks measured for the sliding comparison
  int speed_latents = 60;             // latents per speed measurement (after one warm-up)
  std::vector<int> speed_threads = {1, 2};
  int threads = 2;  // LibTorch threads for everything but the speed measurement
  uint64_t seed = 1;
};

struct MpjpeResult {
  std::string source;  // "held-out data-set clips (test split)" or a file name
  int64_t clips = 0;
  int64_t frames = 0;
  double mpjpe_mm = 0.0;         // mean over frames and joints, global positions
  double root_aligned_mm = 0.0;  // the same after subtracting each frame's pelvis
  // Real clips: the global MPJPE of consecutive 2 s windows, each encoded and decoded on its
  // own from its first frame, so that the root's drift is that of 2 s (0: not measured).
  double window_global_mm = 0.0;
  int64_t windows = 0;
};

struct PromptTrial {
  std::string caption;
  std::string phrasing;  // "unseen words" (held-out verbs) or "unseen sentence" (known verbs)
  uint64_t seed = 0;
  int64_t latents = 0;
  bool ended = false;  // by the end latent (not the block size)
  ProbeResult result;
};

struct FamilyResult {
  std::string family;
  std::string criterion;
  std::vector<PromptTrial> trials;
  int successes() const;
  double success_rate() const;
  // Over the trials of one phrasing tier; 0 when there are none.
  double success_rate(const std::string& phrasing) const;
};

struct ContinuationTrial {
  uint64_t seed = 0;
  int switch_frame = 0;
  bool first_ok = false;           // walk probe on the frames before the switch
  bool second_ok = false;          // turn probe (heading change >= 45 deg left) on the frames after
  double yaw_after_deg = 0.0;      // heading change after the switch (left positive)
  int latents_after = 0;           // latents generated for the second prompt
  bool second_ended = false;       // the second prompt ended via the end latent
  double switch_peak_speed = 0.0;  // m/s, max joint speed within +-4 frames of the switch
  double other_peak_speed = 0.0;   // m/s, max joint speed elsewhere in the stream
  bool smooth() const { return switch_peak_speed <= other_peak_speed; }
};

struct SpeedResult {
  int threads = 0;
  double ms_per_latent_p50 = 0.0;
  double ms_per_latent_p95 = 0.0;
  double realtime_factor = 0.0;  // (frames_per_latent / fps) / median latent time
};

struct EvaluationReport {
  std::string model;  // the model config file
  std::vector<MpjpeResult> reconstruction;
  double real_clip_from = 0.0;  // EvaluationOptions::real_clip_from
  std::vector<FamilyResult> families;
  std::vector<ContinuationTrial> continuation;
  int64_t stop_trials = 0, stop_ended = 0;   // single-prompt generations, those that ended
  double generated_walk_sliding_cm_s = 0.0;  // near-floor toe speed, generated walks
  int64_t generated_walks = 0;
  int64_t generated_floor_samples = 0;  // toe-frame pairs the sliding is averaged over
  double data_walk_sliding_cm_s = 0.0;  // the same measure on the data generator's walks
  int64_t data_walks = 0;
  int64_t data_floor_samples = 0;
  std::vector<SpeedResult> speed;
  double seconds = 0.0;  // wall time of the evaluation

  double overall_success_rate() const;
  double stop_rate() const;
};

// One progress line (the caller prints it).
using EvaluationProgress = std::function<void(const std::string& line)>;

// Runs every measurement. Throws std::runtime_error naming the file for a missing data set or
// real clip, std::invalid_argument for options out of range.
EvaluationReport EvaluateModel(const MotionStreamer& model, const std::string& model_path,
                               const EvaluationOptions& options,
                               const EvaluationProgress& progress = {});

}  // namespace kinema::model
