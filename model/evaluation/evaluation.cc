// Runs the evaluation of model/evaluation/evaluation.h on a loaded MotionStreamer.
//
// Generations run on `options.threads` worker threads with one LibTorch thread each: the
// default model's matrices are small (batch 2 in the diffusion head), so independent streams
// in parallel use two cores far better than one stream with two intra-op threads.
#include "model/evaluation/evaluation.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>

#include "model/dataset/captions.h"
#include "model/dataset/clip.h"
#include "model/dataset/motion_quality.h"
#include "model/evaluation/parts.h"
#include "model/motion/features.h"
#include "model/motion/motion_codec.h"
#include "model/motion/resample.h"
#include "model/torch/motionstreamer.h"
#include "model/torch/torch_runtime.h"
#include "model/training/training_data.h"

namespace kinema::model {
using namespace evaluation_parts;  // NOLINT: this file's own parts
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
constexpr double kFps = 30.0;

// --- TAE reconstruction ---

// Adds one clip's errors (whole latents only: the TAE encodes 4 frames per latent).
void AddReconstruction(const MotionStreamer& model, const FloatArray& raw, MpjpeResult* result,
                       double* global_sum, double* aligned_sum) {
  const int64_t per_latent = model.config().tae.frames_per_latent();
  const int64_t frame_dim = raw.dim(1);
  const int64_t frames = raw.dim(0) / per_latent * per_latent;
  if (frames < per_latent) return;
  FloatArray clip({frames, frame_dim},
                  std::vector<float>(raw.values.begin(), raw.values.begin() + frames * frame_dim));
  const FloatArray decoded =
      model.Denormalize(model.Decode(model.Encode(model.Normalize(clip)).mu));
  const std::vector<SmplPose> truth = Poses(clip.values, frame_dim);
  const std::vector<SmplPose> rebuilt = Poses(decoded.values, frame_dim);
  for (int64_t f = 0; f < frames; ++f) {
    for (int j = 0; j < kJointCount; ++j) {
      *global_sum += (truth[f].positions[j] - rebuilt[f].positions[j]).norm();
      *aligned_sum += ((truth[f].positions[j] - truth[f].positions[0]) -
                       (rebuilt[f].positions[j] - rebuilt[f].positions[0]))
                          .norm();
    }
  }
  result->clips += 1;
  result->frames += frames;
}

void FinishReconstruction(double global_sum, double aligned_sum, MpjpeResult* result) {
  const double samples = static_cast<double>(result->frames) * kJointCount;
  if (samples == 0.0) return;
  result->mpjpe_mm = 1000.0 * global_sum / samples;
  result->root_aligned_mm = 1000.0 * aligned_sum / samples;
}

// --- generation ---

double PeakJointSpeed(const std::vector<SmplPose>& poses, int from, int to) {
  double peak = 0.0;
  for (int f = std::max(1, from); f < std::min<int>(to, static_cast<int>(poses.size())); ++f) {
    for (int j = 0; j < kJointCount; ++j) {
      peak = std::max(peak, (poses[f].positions[j] - poses[f - 1].positions[j]).norm() * kFps);
    }
  }
  return peak;
}

std::vector<SmplPose> Slice(const std::vector<SmplPose>& poses, int from, int to) {
  return {poses.begin() + from, poses.begin() + std::min<int>(to, static_cast<int>(poses.size()))};
}

// Near-floor toe sliding (cm/s) of walks as the data set makes them: single-segment
// walk_forward clips from the same generator, through the 272-dim features (encode, decode)
// exactly as stored. (The data set keeps families only for two-segment clips.)
void MeasureDataWalks(const EvaluationOptions& options, EvaluationReport* report) {
  KinematicQuality quality;
  Rng rng(options.seed);
  ClipSamplerConfig sampler;
  sampler.two_segment_fraction = 0.0;
  sampler.families = {"walk_forward"};
  for (int i = 0; i < options.sliding_reference_clips; ++i) {
    const SynthesizedClip clip = SynthesizeClip(SampleClipSpec(rng, sampler));
    const std::vector<SmplPose> poses = DecodeSequence(EncodeSequence(clip.poses));
    quality.Merge(MeasureKinematics(poses, {}, MeasureSkeleton(poses.front()), kFps));
    ++report->data_walks;
  }
  report->data_walk_sliding_cm_s = 100.0 * quality.mean_near_floor_sliding();
  report->data_floor_samples = quality.near_floor_samples;
}

void CheckOptions(const EvaluationOptions& options) {
  const auto require = [](bool ok, const std::string& what) {
    if (!ok) throw std::invalid_argument("evaluation: " + what);
  };
  require(!options.dataset.empty(), "a data set folder is required");
  require(options.tae_clips >= 1, "tae_clips must be >= 1");
  require(options.captions_per_family >= 1, "captions_per_family must be >= 1");
  require(options.seeds_per_caption >= 1, "seeds_per_caption must be >= 1");
  require(options.continuation_streams >= 0, "continuation_streams must be >= 0");
  require(options.speed_latents >= 1, "speed_latents must be >= 1");
  require(options.threads >= 1, "threads must be >= 1");
  require(std::isfinite(options.real_clip_fps) && options.real_clip_fps > 0.0,
          "real_clip_fps must be > 0");
  require(options.real_clip_from >= 0.0 && options.real_clip_from < 1.0,
          "real_clip_from must lie in [0, 1)");
  for (int t : options.speed_threads) require(t >= 1, "speed thread counts must be >= 1");
  for (const std::string& clip : options.real_clips) {
    if (!fs::is_regular_file(clip)) throw std::runtime_error(clip + ": no such real clip");
  }
}

// The latents per prompt before a generation is cut: options.max_latents, at most the block
// size - 1 (0: the block size - 1).
// The TAE's errors on the first options.tae_clips clips of the data set's test split.
MpjpeResult ReconstructHeldOutClips(const MotionStreamer& model, const EvaluationOptions& options) {
  TrainingSetOptions test;
  test.split = "test";
  test.normalize = false;
  test.max_clips = options.tae_clips;
  const TrainingSet held_out = ReadTrainingSet(options.dataset, test, model.config().tae.frame_dim);
  MpjpeResult result;
  result.source = "held-out data-set clips (test split)";
  double global = 0.0, aligned = 0.0;
  for (const TrainingClip& clip : held_out.clips) {
    AddReconstruction(model, clip.frames, &result, &global, &aligned);
  }
  FinishReconstruction(global, aligned, &result);
  return result;
}

// The frames of `clip` [T, D] from `fraction` of them on.
FloatArray FramesFrom(const FloatArray& clip, double fraction) {
  const int64_t from = static_cast<int64_t>(std::floor(clip.dim(0) * fraction));
  const int64_t dim = clip.dim(1);
  return FloatArray({clip.dim(0) - from, dim},
                    std::vector<float>(clip.values.begin() + from * dim, clip.values.end()));
}

// The TAE's errors on the real clip at `path` (its held-out part when options.real_clip_from is
// set), the source naming the file, its rate and the part.
MpjpeResult ReconstructRealClip(const MotionStreamer& model, const std::string& path,
                                const EvaluationOptions& options) {
  MpjpeResult result;
  result.source = fs::path(path).filename().string();
  if (std::abs(options.real_clip_fps - kFps) > 1e-9) {
    char rate[48];
    std::snprintf(rate, sizeof(rate), " (%g fps, resampled to 30)", options.real_clip_fps);
    result.source += rate;
  }
  FloatArray clip = ReadClipAt30Fps(path, options.real_clip_fps);
  if (options.real_clip_from > 0.0) {  // the held-out part only
    clip = FramesFrom(clip, options.real_clip_from);
    char part[64];
    std::snprintf(part, sizeof(part), ", frames from %.0f %% on (held out)",
                  100.0 * options.real_clip_from);
    result.source += part;
  }
  double global = 0.0, aligned = 0.0;
  AddReconstruction(model, clip, &result, &global, &aligned);
  FinishReconstruction(global, aligned, &result);
  // 2 s windows, each on its own.
  const int64_t window = 2 * static_cast<int64_t>(kFps);
  const int64_t dim = clip.dim(1);
  MpjpeResult windows;
  double window_global = 0.0, window_aligned = 0.0;
  for (int64_t from = 0; from + window <= clip.dim(0); from += window) {
    const FloatArray part({window, dim},
                          std::vector<float>(clip.values.begin() + from * dim,
                                             clip.values.begin() + (from + window) * dim));
    AddReconstruction(model, part, &windows, &window_global, &window_aligned);
  }
  FinishReconstruction(window_global, window_aligned, &windows);
  result.window_global_mm = windows.mpjpe_mm;
  result.windows = windows.clips;
  return result;
}

// TAE reconstruction, whole clips on all threads (LibTorch parallelises the convolutions).
void MeasureReconstruction(const MotionStreamer& model, const EvaluationOptions& options,
                           const EvaluationProgress& progress, EvaluationReport* report) {
  ApplyTorchRuntime({options.threads});
  const MpjpeResult held_out = ReconstructHeldOutClips(model, options);
  report->reconstruction.push_back(held_out);
  Say(progress, "TAE on " + std::to_string(held_out.clips) +
                    " held-out clips: " + std::to_string(held_out.mpjpe_mm) + " mm");
  report->real_clip_from = options.real_clip_from;
  for (const std::string& path : options.real_clips) {
    const MpjpeResult real = ReconstructRealClip(model, path, options);
    report->reconstruction.push_back(real);
    Say(progress, "TAE on " + real.source + ": " + std::to_string(real.mpjpe_mm) + " mm");
  }
}

// One generation of the prompt following: a held-out caption of a probed family and its seed.
struct PromptJob {
  size_t family;
  std::string caption, phrasing;
  uint64_t seed;
};

// The prompt-following generations of every probed family. A family whose templates allow
// fewer distinct captions gets more seeds per caption, so that every family has at least
// captions_per_family x seeds_per_caption runs.
std::vector<PromptJob> PromptJobs(const std::vector<ProbedFamily>& probed,
                                  const EvaluationOptions& options,
                                  const EvaluationProgress& progress) {
  std::vector<PromptJob> jobs;
  for (size_t f = 0; f < probed.size(); ++f) {
    const auto captions = HeldOutCaptions(probed[f], options.captions_per_family, options.seed + f);
    Say(progress, probed[f].name + ": " + std::to_string(captions.size()) + " held-out captions");
    const int runs = options.captions_per_family * options.seeds_per_caption;
    const int seeds = captions.empty()
                          ? 0
                          : std::max<int>(options.seeds_per_caption,
                                          (runs + captions.size() - 1) / captions.size());
    for (const auto& [caption, tier] : captions) {
      for (int s = 0; s < seeds; ++s) {
        jobs.push_back({f, caption, tier, options.seed * 1000003 + jobs.size()});
      }
    }
  }
  return jobs;
}

// The result of each probed family, without trials yet.
std::vector<FamilyResult> EmptyFamilyResults(const std::vector<ProbedFamily>& probed) {
  std::vector<FamilyResult> families;
  for (const ProbedFamily& p : probed) {
    FamilyResult family;
    family.family = p.name;
    family.criterion = p.criterion;
    families.push_back(family);
  }
  return families;
}

// The near-floor sliding of the generated walks (walk_forward prompts), merged across threads.
class WalkSliding {
 public:
  void Add(const std::vector<SmplPose>& poses) {
    const KinematicQuality quality =
        MeasureKinematics(poses, {}, MeasureSkeleton(poses.front()), kFps);
    std::lock_guard<std::mutex> lock(mutex_);
    quality_.Merge(quality);
    ++walks_;
  }
  void Report(EvaluationReport* report) const {
    report->generated_walks += walks_;
    report->generated_walk_sliding_cm_s = 100.0 * quality_.mean_near_floor_sliding();
    report->generated_floor_samples = quality_.near_floor_samples;
  }

 private:
  std::mutex mutex_;
  KinematicQuality quality_;
  int64_t walks_ = 0;
};

// Generates `job`'s prompt and probes the motion; walks go into `sliding` too.
PromptTrial RunPromptTrial(const MotionStreamer& model, const PromptJob& job,
                           const ProbedFamily& family, int block_latents, WalkSliding* sliding) {
  const Generation generation = Generate(model, {job.caption}, job.seed, block_latents);
  const std::vector<SmplPose> poses = Poses(generation.frames, model.config().tae.frame_dim);
  PromptTrial trial;
  trial.caption = job.caption;
  trial.phrasing = job.phrasing;
  trial.seed = job.seed;
  trial.latents = generation.latents;
  trial.ended = generation.ended;
  trial.result = family.probe(poses, kFps);
  if (family.name == "walk_forward" && poses.size() > 1) sliding->Add(poses);
  return trial;
}

// Prompt following (and the stop rate, over the same single-prompt generations).
void MeasurePromptFollowing(const MotionStreamer& model, const EvaluationOptions& options,
                            int block_latents, const EvaluationProgress& progress,
                            EvaluationReport* report) {
  const std::vector<ProbedFamily> probed = ProbedFamilies();
  report->families = EmptyFamilyResults(probed);
  const std::vector<PromptJob> jobs = PromptJobs(probed, options, progress);
  std::vector<PromptTrial> trials(jobs.size());
  WalkSliding sliding;
  RunParallel(
      static_cast<int64_t>(jobs.size()), options.threads, "prompts", progress, [&](int64_t i) {
        trials[i] = RunPromptTrial(model, jobs[i], probed[jobs[i].family], block_latents, &sliding);
      });
  for (size_t i = 0; i < jobs.size(); ++i) {
    report->families[jobs[i].family].trials.push_back(trials[i]);
    ++report->stop_trials;
    if (trials[i].ended) ++report->stop_ended;
  }
  sliding.Report(report);
  for (const FamilyResult& family : report->families) {
    Say(progress, family.family + ": " + std::to_string(family.successes()) + "/" +
                      std::to_string(family.trials.size()));
  }
}

// One streaming continuation with seed `seed`: walk forward, then "turns left" appended.
ContinuationTrial RunContinuationTrial(const MotionStreamer& model, uint64_t seed,
                                       int block_latents) {
  ContinuationTrial trial;
  trial.seed = seed;
  const Generation generation = Generate(model, {"a person walks forward", "a person turns left"},
                                         trial.seed, block_latents / 2);
  const std::vector<SmplPose> poses = Poses(generation.frames, model.config().tae.frame_dim);
  const int cut = std::max(0, generation.switch_frame);
  trial.switch_frame = cut;
  const int total = static_cast<int>(poses.size());
  trial.first_ok = ProbedFamilies()[0].probe(Slice(poses, 0, cut), kFps).success;
  const std::vector<double> yaw = UnwrappedYaw(Slice(poses, cut, total));
  trial.yaw_after_deg = yaw.empty() ? 0.0 : (yaw.back() - yaw.front()) * 180.0 / M_PI;
  trial.second_ok = trial.yaw_after_deg >= 45.0;
  trial.latents_after = (total - cut) / model.config().tae.frames_per_latent();
  trial.second_ended = generation.ended;
  trial.switch_peak_speed = PeakJointSpeed(poses, cut - 4, cut + 5);
  trial.other_peak_speed =
      std::max(PeakJointSpeed(poses, 1, cut - 4), PeakJointSpeed(poses, cut + 5, total));
  return trial;
}

// The speed of one stream at each of options.speed_threads.
void MeasureSpeeds(const MotionStreamer& model, const EvaluationOptions& options,
                   const EvaluationProgress& progress, EvaluationReport* report) {
  for (int threads : options.speed_threads) {
    report->speed.push_back(MeasureSpeed(model, threads, options.speed_latents));
    Say(progress, "speed at " + std::to_string(threads) + " thread(s): " +
                      std::to_string(report->speed.back().ms_per_latent_p50) + " ms/latent");
  }
}

}  // namespace

int FamilyResult::successes() const {
  return static_cast<int>(std::count_if(trials.begin(), trials.end(),
                                        [](const PromptTrial& t) { return t.result.success; }));
}

double FamilyResult::success_rate() const {
  return trials.empty() ? 0.0 : static_cast<double>(successes()) / trials.size();
}

double FamilyResult::success_rate(const std::string& phrasing) const {
  int trials_of_tier = 0, successes_of_tier = 0;
  for (const PromptTrial& t : trials) {
    if (t.phrasing != phrasing) continue;
    ++trials_of_tier;
    successes_of_tier += t.result.success ? 1 : 0;
  }
  return trials_of_tier ? static_cast<double>(successes_of_tier) / trials_of_tier : 0.0;
}

double EvaluationReport::overall_success_rate() const {
  int64_t trials = 0, successes = 0;
  for (const FamilyResult& family : families) {
    trials += family.trials.size();
    successes += family.successes();
  }
  return trials ? static_cast<double>(successes) / trials : 0.0;
}

double EvaluationReport::stop_rate() const {
  return stop_trials ? static_cast<double>(stop_ended) / stop_trials : 0.0;
}

EvaluationReport EvaluateModel(const MotionStreamer& model, const std::string& model_path,
                               const EvaluationOptions& options,
                               const EvaluationProgress& progress) {
  CheckOptions(options);
  const auto start = Clock::now();
  EvaluationReport report;
  report.model = model_path;
  const int block_latents = GenerationLatents(model, options.max_latents);
  MeasureReconstruction(model, options, progress, &report);
  MeasurePromptFollowing(model, options, block_latents, progress, &report);

  report.continuation.resize(options.continuation_streams);
  RunParallel(options.continuation_streams, options.threads, "continuation", progress,
              [&](int64_t i) {
                report.continuation[i] =
                    RunContinuationTrial(model, options.seed * 7919 + i, block_latents);
              });

  Say(progress, "foot sliding reference: procedural walks");
  MeasureDataWalks(options, &report);
  MeasureSpeeds(model, options, progress, &report);
  ApplyTorchRuntime({options.threads});
  report.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return report;
}

}  // namespace kinema::model
