// The TAE trainer and the latent extraction (model/training/tae_training.h), on the inference
// CausalTae.
#include "model/training/tae_training.h"

#include <ATen/ATen.h>
#include <c10/core/InferenceMode.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>
#include <stdexcept>

#include "model/checkpoint/safetensors.h"
#include "model/motion/npy.h"
#include "model/torch/causal_tae.h"
#include "model/torch/torch_runtime.h"
#include "model/training/checkpoint.h"
#include "model/training/initial_weights.h"
#include "model/training/progress.h"
#include "model/training/real_clip_variants.h"
#include "model/training/training_data.h"
#include "model/training/training_util.h"
#include "msgs/clock.h"

namespace kinema::model {
namespace {

namespace fs = std::filesystem;
using torch_impl::AdamW;
using torch_impl::CausalTae;
using torch_impl::TensorMap;

constexpr int kRootDims = 8;  // root velocity, height and rotation features come first
constexpr double kLogSigmaFloor = -6.0;

// sum of the Gaussian NLL of `target` given `prediction` and the optimal sigma of this batch
// (the RMS error, log soft-clipped below at -6), over every element.
at::Tensor OptimalSigmaNll(const at::Tensor& prediction, const at::Tensor& target) {
  const at::Tensor error = target - prediction;
  const at::Tensor log_sigma =
      kLogSigmaFloor + at::softplus(at::log(at::sqrt(error.pow(2).mean())) - kLogSigmaFloor);
  return (0.5 * (error / at::exp(log_sigma)).pow(2) + log_sigma + 0.5 * std::log(2.0 * M_PI)).sum();
}

// Per-frame values [B, T] with frame 0's set to zero: a window's first frame is its world
// frame, and what led into it does not count.
at::Tensor FromFrameOne(const at::Tensor& per_frame) {
  const int64_t frames = per_frame.size(1);
  return at::cat(
      {at::zeros({per_frame.size(0), 1}, per_frame.options()), per_frame.narrow(1, 1, frames - 1)},
      1);
}

// The heading [B, T] (radians) of every frame of de-normalised features [B, T, frame_dim],
// integrated from the window's first frame. The heading change M(d) is a Y rotation: its 6D
// rows are [cos d, 0, sin d] and [0, 1, 0].
at::Tensor WindowHeading(const at::Tensor& features) {
  return FromFrameOne(at::atan2(features.select(2, 4), features.select(2, 2))).cumsum(1);
}

// The root's ground path [B, T, 2] (x, z metres) from the window's first frame: each frame's
// velocity turned by the heading of the frame before and summed (route A, step 2).
at::Tensor WindowRootPath(const at::Tensor& features) {
  const at::Tensor heading = WindowHeading(features);
  const at::Tensor before = FromFrameOne(heading.roll(1, 1));  // frame t: the heading of t - 1
  const at::Tensor c = at::cos(before), s = at::sin(before);
  const at::Tensor vx = features.select(2, 0), vz = features.select(2, 1);
  // Frame 0's velocity led into the window: the path starts at the origin.
  return at::stack(
      {FromFrameOne(c * vx - s * vz).cumsum(1), FromFrameOne(s * vx + c * vz).cumsum(1)}, 2);
}

// Joint positions relative to the pelvis, turned by the heading integrated from the window's
// first frame (route A of the 272 representation with that frame as the world's): [B, T, 22, 3]
// metres from de-normalised features [B, T, frame_dim]. The evaluation's root-aligned MPJPE
// measures these, so a small bias of the heading change, which the per-frame terms weigh
// little but which turns the whole body as it adds up, counts here as it does there.
at::Tensor WindowPositions(const at::Tensor& features) {
  const int64_t batch = features.size(0), frames = features.size(1);
  const at::Tensor heading = WindowHeading(features).unsqueeze(2);  // [B, T, 1]
  const at::Tensor joints = features.narrow(2, 8, 66).reshape({batch, frames, 22, 3});
  const at::Tensor relative = joints - joints.narrow(2, 0, 1);
  const at::Tensor x = relative.select(3, 0), y = relative.select(3, 1), z = relative.select(3, 2);
  const at::Tensor c = at::cos(heading), s = at::sin(heading);
  // The inverse heading H^T = RotationY(-heading) takes heading-free positions to the world.
  return at::stack({c * x - s * z, y, s * x + c * z}, 3);
}

struct TaeLoss {
  at::Tensor reconstruction, root, kl, total;
};
TaeLoss ComputeLoss(const at::Tensor& target, const at::Tensor& prediction, const at::Tensor& mu,
                    const at::Tensor& logvar, double root_weight) {
  TaeLoss loss;
  loss.reconstruction = OptimalSigmaNll(prediction, target);
  loss.root = OptimalSigmaNll(prediction.narrow(2, 0, kRootDims), target.narrow(2, 0, kRootDims));
  loss.kl = (-0.5 * (1 + logvar - mu.pow(2) - logvar.exp()).sum({1, 2})).mean();
  loss.total = loss.reconstruction + root_weight * loss.root + loss.kl;
  return loss;
}

// Why a real-clip mix is unusable, or "" when it is fine.
std::string RealClipMixProblem(const RealClipMix& m) {
  if (!(m.train_fraction > 0 && m.train_fraction <= 1))
    return "the real clips' training fraction must lie in (0, 1]";
  if (!(m.share >= 0 && m.share <= 1)) return "the real share must lie in [0, 1]";
  if (m.share > 0 && m.clips.empty()) return "a real share without --real-clip files";
  if (!m.clips.empty() && !(m.share > 0)) return "--real-clip files with a real share of 0";
  if (!(m.fps > 0)) return "the real clips' frame rate must be > 0";
  return "";
}

// What a resumed run must share with the checkpoint about the real clips.
nlohmann::json RealClipIdentity(const RealClipMix& m) {
  std::vector<std::string> names;
  for (const std::string& path : m.clips) names.push_back(fs::path(path).filename().string());
  nlohmann::json identity = {{"real_clips", names},
                             {"real_clip_fps", m.fps},
                             {"real_train_fraction", m.train_fraction},
                             {"real_share", m.share}};
  // Only when augmented: an unaugmented run keeps the identity it always had.
  const RealClipAugmentation& a = m.augmentation;
  if (a.speeds != std::vector<double>{1.0} || a.posed_copies > 0) {
    identity["real_augmentation"] = {{"speeds", a.speeds},
                                     {"posed_copies", a.posed_copies},
                                     {"joint_jitter_deg", a.joint_jitter_deg},
                                     {"bone_jitter", a.bone_jitter},
                                     {"seed", a.seed}};
  }
  return identity;
}

// The training parts of the real clips at 30 fps, normalised with the data set's statistics.
std::vector<FloatArray> ReadRealTrainingParts(const RealClipMix& m, const TrainingSet& data,
                                              int64_t window, int64_t frame_dim) {
  std::vector<FloatArray> parts;
  for (const std::string& path : m.clips) {
    for (FloatArray& part : RealClipVariants(path, m.fps, m.train_fraction, m.augmentation)) {
      const int64_t frames = part.dim(0);
      if (frames < window) {
        throw std::runtime_error(path + ": its training part has " + std::to_string(frames) +
                                 " frames at 30 fps, fewer than a window of " +
                                 std::to_string(window) + " (at the fastest playback speed)");
      }
      std::vector<float>& values = part.values;
      for (size_t i = 0; i < values.size(); ++i) {
        const size_t j = i % static_cast<size_t>(frame_dim);
        values[i] = (values[i] - data.mean[j]) / data.std[j];
      }
      parts.push_back(std::move(part));
    }
  }
  return parts;
}

// One step's windows [batch, window, frame_dim]: each from a random clip at a random start,
// from the real parts with probability `real_share`. Without real parts the draws are those of
// a run that never had any. Returns how many windows are real; `is_real` (if given) receives
// which.
int DrawWindows(const std::vector<const FloatArray*>& clips, const std::vector<FloatArray>& real,
                double real_share, std::mt19937_64& rng, at::Tensor* batch,
                std::vector<bool>* is_real = nullptr) {
  const int64_t count = batch->size(0), window = batch->size(1), frame_dim = batch->size(2);
  float* out = batch->data_ptr<float>();
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int real_windows = 0;
  for (int64_t b = 0; b < count; ++b) {
    const bool from_real = !real.empty() && unit(rng) < real_share;
    const FloatArray& clip = from_real ? real[rng() % real.size()] : *clips[rng() % clips.size()];
    real_windows += from_real ? 1 : 0;
    if (is_real) is_real->push_back(from_real);
    const int64_t start = static_cast<int64_t>(rng() % (clip.dim(0) - window + 1));
    std::copy_n(clip.values.data() + start * frame_dim, window * frame_dim,
                out + b * window * frame_dim);
  }
  return real_windows;
}

void CheckOptions(const TaeTrainingOptions& o) {
  const auto fail = [](const std::string& what) {
    throw std::invalid_argument("kinema_train tae: " + what);
  };
  if (o.dataset.empty()) fail("no data set folder given");
  if (o.work.empty()) fail("no work folder given");
  if (o.iterations < 1) fail("iterations must be >= 1");
  if (o.batch < 1) fail("batch must be >= 1");
  if (o.window < o.tae.frames_per_latent() || o.window % o.tae.frames_per_latent() != 0)
    fail("window must be a positive multiple of " + std::to_string(o.tae.frames_per_latent()));
  if (!(o.learning_rate > 0)) fail("learning rate must be > 0");
  if (o.warmup < 0 || o.checkpoint_every < 1 || o.log_every < 1)
    fail("warmup must be >= 0, checkpoint and log intervals >= 1");
  if (const std::string problem = RealClipMixProblem(o.real); !problem.empty()) fail(problem);
}

// What a resumed run must share with the checkpoint to continue the same computation.
nlohmann::json TaeIdentity(const TaeTrainingOptions& o) {
  nlohmann::json identity = {{"dataset", fs::absolute(o.dataset).lexically_normal().string()},
                             {"width", o.tae.width},
                             {"down_t", o.tae.down_t},
                             {"depth", o.tae.depth},
                             {"dilation_growth_rate", o.tae.dilation_growth_rate},
                             {"latent_dim", o.tae.latent_dim},
                             {"iterations", o.iterations},
                             {"batch", o.batch},
                             {"window", o.window},
                             {"learning_rate", o.learning_rate},
                             {"weight_decay", o.weight_decay},
                             {"warmup", o.warmup},
                             {"root_weight", o.root_weight},
                             {"seed", o.seed},
                             {"max_clips", o.max_clips}};
  // Only with real clips: a run without them keeps the identity it always had.
  if (!o.real.clips.empty()) identity.update(RealClipIdentity(o.real));
  return identity;
}

ModelConfig TaeOnly(const TaeConfig& tae) {
  ModelConfig config;
  config.tae = tae;
  return config;
}

// The losses of the iterations since the last progress report, averaged into the next one.
class ProgressInterval {
 public:
  void Add(const std::map<std::string, double>& losses) {
    for (const auto& [name, value] : losses) sums_[name] += value;
    ++count_;
  }
  void Report(const ProgressCallback& progress, const char* stage, int64_t done, int64_t iterations,
              double learning_rate) {
    TrainingProgress p;
    p.stage = stage;
    p.iteration = done;
    p.iterations = iterations;
    for (const auto& [name, sum] : sums_) p.losses[name] = sum / count_;
    p.learning_rate = learning_rate;
    p.iterations_per_second = count_ / std::max(1e-9, msgs::SecondsSince(start_));
    p.eta_seconds = (iterations - done) / p.iterations_per_second;
    progress(p);
    sums_.clear();
    count_ = 0;
    start_ = std::chrono::steady_clock::now();
  }

 private:
  std::map<std::string, double> sums_;
  int64_t count_ = 0;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

}  // namespace

TaeLossTerms ComputeTaeLoss(const FloatArray& target, const FloatArray& prediction,
                            const FloatArray& mu, const FloatArray& logvar, double root_weight) {
  at::NoGradGuard no_grad;
  const TaeLoss loss =
      ComputeLoss(torch_impl::FromArray(target), torch_impl::FromArray(prediction),
                  torch_impl::FromArray(mu), torch_impl::FromArray(logvar), root_weight);
  return {loss.reconstruction.item<double>(), loss.root.item<double>(), loss.kl.item<double>(),
          loss.total.item<double>()};
}

namespace {
// One window [1, T, D] of features [T, D], or std::invalid_argument naming `what`.
at::Tensor CheckedWindow(const FloatArray& features, const char* what) {
  if (features.shape.size() != 2 || features.dim(0) < 1 || features.dim(1) < 74) {
    throw std::invalid_argument(std::string(what) + ": features must be [T >= 1, >= 74]");
  }
  return torch_impl::FromArray(features).unsqueeze(0);
}
}  // namespace

FloatArray PelvisRelativeWorldPositions(const FloatArray& features) {
  at::NoGradGuard no_grad;
  return torch_impl::ToArray(
      WindowPositions(CheckedWindow(features, "PelvisRelativeWorldPositions")).squeeze(0));
}

FloatArray RootPathFromFirstFrame(const FloatArray& features) {
  at::NoGradGuard no_grad;
  return torch_impl::ToArray(
      WindowRootPath(CheckedWindow(features, "RootPathFromFirstFrame")).squeeze(0));
}

TrainingResult TrainTae(const TaeTrainingOptions& options, const ProgressCallback& progress) {
  CheckOptions(options);
  ApplyTorchRuntime({options.threads});
  TrainingSetOptions read;
  read.max_clips = options.max_clips;
  TrainingSet data = ReadTrainingSet(options.dataset, read, options.tae.frame_dim);
  std::vector<const FloatArray*> clips;  // those long enough for a window
  for (const TrainingClip& clip : data.clips) {
    if (clip.frames.dim(0) >= options.window) clips.push_back(&clip.frames);
  }
  if (clips.empty()) {
    throw std::runtime_error(options.dataset + ": no training clip has " +
                             std::to_string(options.window) + " frames or more");
  }
  const std::vector<FloatArray> real =
      ReadRealTrainingParts(options.real, data, options.window, options.tae.frame_dim);

  const std::string dir = (fs::path(options.work) / "tae").string();
  const nlohmann::json identity = TaeIdentity(options);
  training::Checkpoint checkpoint;
  const bool resumed = training::ResumeRun(dir, identity, &checkpoint);
  if (resumed) {
    CheckWeights(checkpoint.weights, CausalTae::ExpectedWeights(options.tae), dir);
  } else {
    checkpoint.weights = training::InitialTaeWeights(TaeOnly(options.tae), options.seed);
  }
  TensorMap parameters = torch_impl::ToParameters(checkpoint.weights);
  AdamW optimizer(parameters, {0.9, 0.99, 1e-8, options.weight_decay});
  if (resumed) optimizer.Load(checkpoint.optimizer, checkpoint.iteration);
  const CausalTae tae(options.tae, parameters);

  TrainingResult result;
  result.resumed_from = checkpoint.iteration;
  const int64_t window = options.window, frame_dim = options.tae.frame_dim;
  ProgressInterval reports;
  const auto save = [&](int64_t iteration, const std::map<std::string, double>& losses) {
    training::Checkpoint out;
    out.iteration = iteration;
    out.weights = torch_impl::ToStateDict(parameters);
    out.optimizer = torch_impl::ToStateDict(optimizer.State());
    out.state_json = training::RunState("tae", iteration, identity, losses);
    training::WriteCheckpoint(dir, out);
  };

  const int64_t stop =
      options.stop_at > 0 ? std::min(options.stop_at, options.iterations) : options.iterations;
  for (int64_t it = checkpoint.iteration; it < stop; ++it) {
    // The batch: random windows of random clips, from this iteration's seed alone.
    std::mt19937_64 rng(torch_impl::IterationSeed(options.seed, it, 0));
    at::Tensor batch = at::empty({options.batch, window, frame_dim});
    const int real_windows = DrawWindows(clips, real, options.real.share, rng, &batch);
    at::Tensor mu, logvar;
    tae.Encode(batch, &mu, &logvar);
    const at::Tensor noise =
        at::randn(mu.sizes(), torch_impl::IterationGenerator(options.seed, it, 1));
    const at::Tensor z = mu + noise * at::exp(0.5 * logvar);
    const TaeLoss loss = ComputeLoss(batch, tae.Decode(z), mu, logvar, options.root_weight);
    const double total = loss.total.item<double>();
    if (!std::isfinite(total)) {
      throw std::runtime_error("kinema_train tae: the loss is not finite (" +
                               std::to_string(total) + ") at iteration " + std::to_string(it + 1) +
                               "; the last checkpoint in " + dir +
                               " is intact (try a lower learning rate)");
    }
    loss.total.backward();
    const double lr = torch_impl::ScheduledLearningRate(options.learning_rate, it, options.warmup,
                                                        options.iterations);
    optimizer.Step(lr);

    result.losses = {{"total", total},
                     {"reconstruction", loss.reconstruction.item<double>()},
                     {"root", loss.root.item<double>()},
                     {"kl", loss.kl.item<double>()}};
    if (!real.empty()) result.losses["real_windows"] = real_windows;
    result.loss_history.push_back(total);
    reports.Add(result.losses);
    const int64_t done = it + 1;
    if (done % options.checkpoint_every == 0 || done == stop) save(done, result.losses);
    if (progress && (done % options.log_every == 0 || done == stop)) {
      reports.Report(progress, "tae", done, options.iterations, lr);
    }
  }
  result.iterations = std::max(stop, checkpoint.iteration);
  result.output = dir;
  return result;
}

int64_t ExtractLatents(const ExtractLatentsOptions& options) {
  ApplyTorchRuntime({options.threads});
  const std::string tae_dir = (fs::path(options.work) / "tae").string();
  training::Checkpoint checkpoint;
  if (!training::ReadCheckpoint(tae_dir, &checkpoint)) {
    throw std::runtime_error(tae_dir + ": no TAE checkpoint (run kinema_train tae first)");
  }
  CheckWeights(checkpoint.weights, CausalTae::ExpectedWeights(options.tae), tae_dir);
  const fs::path out = fs::path(options.work) / "latents";
  fs::create_directories(out);
  c10::InferenceMode inference;
  StateDict encoder_weights = checkpoint.weights;
  if (options.float16_encoder) torch_impl::RoundAsShipped(&encoder_weights);
  const CausalTae tae(options.tae, encoder_weights);

  int64_t count = 0;
  for (const char* split : {"train", "val", "test"}) {
    TrainingSetOptions read;
    read.split = split;
    read.max_clips = options.max_clips;
    const TrainingSet data = ReadTrainingSet(options.dataset, read, options.tae.frame_dim);
    for (const TrainingClip& clip : data.clips) {
      if (clip.frames.dim(0) < options.tae.frames_per_latent()) continue;
      at::Tensor mu, logvar;
      tae.Encode(torch_impl::FromArray(clip.frames).unsqueeze(0), &mu, &logvar);
      // The published extraction keeps the sampled z (the AR model learns the TAE's posterior).
      const at::Tensor noise = at::randn(
          mu.sizes(), torch_impl::IterationGenerator(options.seed, std::stoll(clip.id), 2));
      const FloatArray z = torch_impl::ToArray((mu + noise * at::exp(0.5 * logvar)).squeeze(0));
      WriteNpy((out / (clip.id + ".npy")).string(), z.shape, z.values);
      ++count;
    }
    if (std::string(split) == "train") {
      WriteNpy((out / "mean.npy").string(), {options.tae.frame_dim}, data.mean);
      WriteNpy((out / "std.npy").string(), {options.tae.frame_dim}, data.std);
    }
  }
  // The model's own end latent: mu of frames_per_latent zero frames (the mean pose).
  at::Tensor mu, logvar;
  tae.Encode(at::zeros({1, options.tae.frames_per_latent(), options.tae.frame_dim}), &mu, &logvar);
  const FloatArray end = torch_impl::ToArray(mu.reshape({1, options.tae.latent_dim}));
  WriteNpy((out / "end_latent.npy").string(), end.shape, end.values);
  WriteSafetensors((out / "tae.safetensors").string(), checkpoint.weights,
                   {{"format", "kinema-tae"}, {"iteration", std::to_string(checkpoint.iteration)}});
  return count;
}

}  // namespace kinema::model

namespace kinema::model {
namespace {

bool IsDecoderWeight(const std::string& name) {
  return name.rfind("tae.decoder.", 0) == 0 || name.rfind("tae.decode_proj.", 0) == 0;
}

// How far an encoder that trains has moved from the one the AR model learnt its latents of:
// the squared change of mu and log-variance, summed, on the procedural windows of the batch and
// on the mean pose (the end latent). The real windows are free to move.
at::Tensor EncoderAnchorLoss(const CausalTae& tae, const CausalTae& anchor, const at::Tensor& batch,
                             const at::Tensor& mu, const at::Tensor& logvar,
                             const std::vector<bool>& is_real, const at::Tensor& mean_pose,
                             const at::Tensor& end_mu, const at::Tensor& end_logvar) {
  std::vector<int64_t> procedural;
  for (size_t b = 0; b < is_real.size(); ++b) {
    if (!is_real[b]) procedural.push_back(static_cast<int64_t>(b));
  }
  at::Tensor end_now_mu, end_now_logvar;
  tae.Encode(mean_pose, &end_now_mu, &end_now_logvar);
  at::Tensor loss = (end_now_mu - end_mu).pow(2).sum() + (end_now_logvar - end_logvar).pow(2).sum();
  if (procedural.empty()) return loss;
  const at::Tensor rows = at::tensor(procedural, at::kLong);
  at::Tensor anchor_mu, anchor_logvar;
  {
    at::NoGradGuard frozen;
    anchor.Encode(batch.index_select(0, rows), &anchor_mu, &anchor_logvar);
  }
  return loss + (mu.index_select(0, rows) - anchor_mu).pow(2).sum() +
         (logvar.index_select(0, rows) - anchor_logvar).pow(2).sum();
}

void CheckOptions(const DecoderTuningOptions& o) {
  const auto fail = [](const std::string& what) {
    throw std::invalid_argument("kinema_train decoder: " + what);
  };
  if (o.dataset.empty()) fail("no data set folder given");
  if (o.work.empty()) fail("no work folder given");
  if (o.iterations < 1 || o.batch < 1) fail("iterations and batch must be >= 1");
  if (o.window < o.tae.frames_per_latent() || o.window % o.tae.frames_per_latent() != 0)
    fail("window must be a positive multiple of " + std::to_string(o.tae.frames_per_latent()));
  if (!(o.learning_rate > 0)) fail("learning rate must be > 0");
  if (const std::string problem = RealClipMixProblem(o.real); !problem.empty()) fail(problem);
  if (o.warmup < 0 || o.checkpoint_every < 1 || o.log_every < 1)
    fail("warmup must be >= 0, checkpoint and log intervals >= 1");
  if (!(std::isfinite(o.encoder_anchor) && o.encoder_anchor >= 0))
    fail("the encoder anchor must be >= 0 (0: the encoder stays frozen)");
  if (!(std::isfinite(o.position_weight) && o.position_weight >= 0))
    fail("the position weight must be >= 0 (0: no position term)");
  if (!(std::isfinite(o.path_weight) && o.path_weight >= 0))
    fail("the path weight must be >= 0 (0: no path term)");
}

nlohmann::json DecoderIdentity(const DecoderTuningOptions& o) {
  nlohmann::json identity = {{"dataset", fs::absolute(o.dataset).lexically_normal().string()},
                             {"iterations", o.iterations},
                             {"batch", o.batch},
                             {"window", o.window},
                             {"learning_rate", o.learning_rate},
                             {"warmup", o.warmup},
                             {"root_weight", o.root_weight},
                             {"seed", o.seed},
                             {"max_clips", o.max_clips}};
  identity.update(RealClipIdentity(o.real));
  // Only when the encoder trains: a frozen-encoder run keeps the identity it always had.
  if (o.encoder_anchor > 0) identity["encoder_anchor"] = o.encoder_anchor;
  if (o.position_weight > 0) identity["position_weight"] = o.position_weight;
  if (o.path_weight > 0) identity["path_weight"] = o.path_weight;
  return identity;
}

}  // namespace

TrainingResult TuneDecoder(const DecoderTuningOptions& options, const ProgressCallback& progress) {
  CheckOptions(options);
  ApplyTorchRuntime({options.threads});
  const fs::path model_file = fs::path(options.work) / "model" / "model.safetensors";
  if (!fs::exists(model_file)) {
    throw std::runtime_error(model_file.string() +
                             ": no trained model (run kinema_train ar first)");
  }
  TrainingSetOptions read;
  read.max_clips = options.max_clips;
  const TrainingSet data = ReadTrainingSet(options.dataset, read, options.tae.frame_dim);
  const int64_t window = options.window, frame_dim = options.tae.frame_dim;
  std::vector<const FloatArray*> clips;
  for (const TrainingClip& clip : data.clips) {
    if (clip.frames.dim(0) >= window) clips.push_back(&clip.frames);
  }
  if (clips.empty()) throw std::runtime_error(options.dataset + ": no clip fills a window");
  const std::vector<FloatArray> real = ReadRealTrainingParts(options.real, data, window, frame_dim);

  StateDict stored = ReadSafetensors(model_file.string());
  StateDict tae_weights;
  for (const auto& [name, tensor] : stored) {
    if (name.rfind("tae.", 0) == 0) tae_weights.emplace(name, tensor);
  }
  CheckWeights(tae_weights, CausalTae::ExpectedWeights(options.tae), model_file.string());

  const std::string dir = (fs::path(options.work) / "decoder").string();
  const nlohmann::json identity = DecoderIdentity(options);
  training::Checkpoint checkpoint;
  const bool resumed = training::ResumeRun(dir, identity, &checkpoint);
  const bool tune_encoder = options.encoder_anchor > 0;
  // The encoder as the AR model learnt its latents: the anchor of an encoder that trains.
  const TensorMap original = torch_impl::ToParameters(tae_weights);
  for (const auto& [name, tensor] : original) tensor.requires_grad_(false);
  const CausalTae anchor(options.tae, original);
  if (resumed) {
    for (const auto& [name, tensor] : checkpoint.weights) tae_weights.at(name) = tensor;
  }
  TensorMap all = torch_impl::ToParameters(tae_weights);
  TensorMap tuned;  // the decoder's entries, and the encoder's when it trains
  for (auto& [name, tensor] : all) {
    if (IsDecoderWeight(name) || tune_encoder) {
      tuned.emplace(name, tensor);
    } else {
      tensor.requires_grad_(false);  // the encoder is frozen
    }
  }
  AdamW optimizer(tuned, {0.9, 0.99, 1e-8, 0.0});
  if (resumed) optimizer.Load(checkpoint.optimizer, checkpoint.iteration);
  const CausalTae tae(options.tae, all);
  // Four frames of the mean pose: their encoding is the model's end latent.
  const at::Tensor mean_pose = at::zeros({1, options.tae.frames_per_latent(), frame_dim});
  at::Tensor end_mu, end_logvar;
  {
    at::NoGradGuard frozen;
    anchor.Encode(mean_pose, &end_mu, &end_logvar);
  }

  // The data set's statistics, which undo the normalisation for the position and path terms.
  const at::Tensor scale = at::tensor(data.std).reshape({1, 1, frame_dim});
  const at::Tensor offset = at::tensor(data.mean).reshape({1, 1, frame_dim});

  TrainingResult result;
  result.resumed_from = checkpoint.iteration;
  ProgressInterval reports;
  for (int64_t it = checkpoint.iteration; it < options.iterations; ++it) {
    std::mt19937_64 rng(torch_impl::IterationSeed(options.seed, it, 0));
    at::Tensor batch = at::empty({options.batch, window, frame_dim});
    std::vector<bool> is_real;
    const int real_windows = DrawWindows(clips, real, options.real.share, rng, &batch, &is_real);
    at::Tensor mu, logvar, anchored;
    if (tune_encoder) {
      tae.Encode(batch, &mu, &logvar);
      anchored =
          EncoderAnchorLoss(tae, anchor, batch, mu, logvar, is_real, mean_pose, end_mu, end_logvar);
    } else {
      at::NoGradGuard frozen;
      tae.Encode(batch, &mu, &logvar);
    }
    const at::Tensor noise =
        at::randn(mu.sizes(), torch_impl::IterationGenerator(options.seed, it, 1));
    const at::Tensor z = mu + noise * at::exp(0.5 * logvar);
    const at::Tensor prediction = tae.Decode(z);
    const TaeLoss loss = ComputeLoss(batch, prediction, mu, logvar, options.root_weight);
    at::Tensor trained = loss.reconstruction + options.root_weight * loss.root;
    if (tune_encoder) trained = trained + loss.kl + options.encoder_anchor * anchored;
    at::Tensor positions, path;
    if (options.position_weight > 0 || options.path_weight > 0) {
      const at::Tensor predicted = prediction * scale + offset, truth = batch * scale + offset;
      if (options.position_weight > 0) {
        positions = OptimalSigmaNll(WindowPositions(predicted), WindowPositions(truth));
        trained = trained + options.position_weight * positions;
      }
      if (options.path_weight > 0) {
        path = OptimalSigmaNll(WindowRootPath(predicted), WindowRootPath(truth));
        trained = trained + options.path_weight * path;
      }
    }
    const double total = trained.item<double>();
    if (!std::isfinite(total)) {
      throw std::runtime_error("kinema_train decoder: the loss is not finite at iteration " +
                               std::to_string(it + 1) + "; the last checkpoint in " + dir +
                               " is intact (try a lower learning rate)");
    }
    trained.backward();
    const double lr = torch_impl::ScheduledLearningRate(options.learning_rate, it, options.warmup,
                                                        options.iterations);
    optimizer.Step(lr);
    result.losses = {{"total", total},
                     {"reconstruction", loss.reconstruction.item<double>()},
                     {"root", loss.root.item<double>()},
                     {"real_windows", real_windows}};
    if (tune_encoder) result.losses["anchor"] = anchored.item<double>();
    if (options.position_weight > 0) result.losses["positions"] = positions.item<double>();
    if (options.path_weight > 0) result.losses["path"] = path.item<double>();
    result.loss_history.push_back(total);
    reports.Add(result.losses);
    const int64_t done = it + 1;
    if (done % options.checkpoint_every == 0 || done == options.iterations) {
      training::Checkpoint save;
      save.iteration = done;
      save.weights = torch_impl::ToStateDict(tuned);
      save.optimizer = torch_impl::ToStateDict(optimizer.State());
      save.state_json = training::RunState("decoder", done, identity, result.losses);
      training::WriteCheckpoint(dir, save);
    }
    if (progress && (done % options.log_every == 0 || done == options.iterations)) {
      reports.Report(progress, "decoder", done, options.iterations, lr);
    }
  }

  // Back into the model, each tuned entry in the precision it was stored in.
  for (const auto& [name, tensor] : torch_impl::ToStateDict(tuned)) {
    TensorData& target = stored.at(name);
    target = target.dtype() == DType::kFloat16 ? torch_impl::ToFloat16(tensor) : tensor;
  }
  WriteSafetensors(
      model_file.string(), stored,
      {{"format", "kinema-trained"}, {"decoder_tuned", std::to_string(options.iterations)}});
  if (tune_encoder) {
    // The end latent of the encoder as stored (its matrices rounded as they were).
    StateDict shipped;
    for (const auto& [name, tensor] : stored) {
      if (name.rfind("tae.", 0) == 0) shipped.emplace(name, tensor);
    }
    at::NoGradGuard frozen;
    const CausalTae tuned_tae(options.tae, torch_impl::ToParameters(shipped));
    at::Tensor mu, logvar;
    tuned_tae.Encode(mean_pose, &mu, &logvar);
    const FloatArray end = torch_impl::ToArray(mu.reshape({1, options.tae.latent_dim}));
    WriteNpy((fs::path(options.work) / "model" / "end_latent.npy").string(), end.shape, end.values);
    result.losses["end_latent_shift"] =
        (mu.reshape({-1}) - end_mu.reshape({-1})).norm().item<double>();
  }
  result.iterations = std::max(options.iterations, checkpoint.iteration);
  result.output = model_file.string();
  return result;
}

}  // namespace kinema::model
