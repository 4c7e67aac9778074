// The TAE trainer and the latent extraction (model/training/tae_training.h), on the inference
// CausalTae.
#include "model/training/tae_training.h"

#include <ATen/ATen.h>
#include <c10/core/InferenceMode.h>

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
#include "model/training/training_loop.h"
#include "model/training/training_util.h"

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

// The clips of `data` with at least `window` frames: those a window is drawn from.
std::vector<const FloatArray*> ClipsFillingWindow(const TrainingSet& data, int64_t window) {
  std::vector<const FloatArray*> clips;
  for (const TrainingClip& clip : data.clips) {
    if (clip.frames.dim(0) >= window) clips.push_back(&clip.frames);
  }
  return clips;
}

// A sample z [B, T', latent_dim] of the posterior N(mu, exp(logvar)), the noise from
// `generator`.
at::Tensor SampleLatents(const at::Tensor& mu, const at::Tensor& logvar, at::Generator generator) {
  const at::Tensor noise = at::randn(mu.sizes(), generator);
  return mu + noise * at::exp(0.5 * logvar);
}

// The window length must be a positive multiple of the frames per latent.
void CheckWindow(const std::string& trainer, int window, const TaeConfig& tae) {
  if (window < tae.frames_per_latent() || window % tae.frames_per_latent() != 0) {
    training::FailOption(trainer, "window must be a positive multiple of " +
                                      std::to_string(tae.frames_per_latent()));
  }
}

// The loss values TrainTae and TuneDecoder both report: the trained total, the reconstruction
// and the (unweighted) root term.
std::map<std::string, double> ReconstructionLosses(double total, const TaeLoss& loss) {
  return {{"total", total},
          {"reconstruction", loss.reconstruction.item<double>()},
          {"root", loss.root.item<double>()}};
}

void CheckOptions(const TaeTrainingOptions& o) {
  const auto fail = [](const std::string& what) { training::FailOption("tae", what); };
  training::CheckFolders("tae", o.dataset, o.work);
  if (o.iterations < 1) fail("iterations must be >= 1");
  if (o.batch < 1) fail("batch must be >= 1");
  CheckWindow("tae", o.window, o.tae);
  if (!(o.learning_rate > 0)) fail("learning rate must be > 0");
  training::CheckIntervals("tae", o.warmup, o.checkpoint_every, o.log_every);
  if (const std::string problem = RealClipMixProblem(o.real); !problem.empty()) fail(problem);
}

// What a resumed run must share with the checkpoint to continue the same computation.
nlohmann::json TaeIdentity(const TaeTrainingOptions& o) {
  nlohmann::json identity = training::CommonIdentity(o, o.warmup);
  identity.update({{"width", o.tae.width},
                   {"down_t", o.tae.down_t},
                   {"depth", o.tae.depth},
                   {"dilation_growth_rate", o.tae.dilation_growth_rate},
                   {"latent_dim", o.tae.latent_dim},
                   {"window", o.window},
                   {"weight_decay", o.weight_decay},
                   {"root_weight", o.root_weight}});
  // Only with real clips: a run without them keeps the identity it always had.
  if (!o.real.clips.empty()) identity.update(RealClipIdentity(o.real));
  return identity;
}

ModelConfig TaeOnly(const TaeConfig& tae) {
  ModelConfig config;
  config.tae = tae;
  return config;
}

// One step of the TAE at 0-based iteration `it`: random windows of random clips (from this
// iteration's seed alone), encoded, sampled, decoded, and the parameters updated. Throws for a
// non-finite loss, naming the checkpoint folder `dir`.
training::StepResult TaeStep(const CausalTae& tae, const std::vector<const FloatArray*>& clips,
                             const std::vector<FloatArray>& real, const TaeTrainingOptions& options,
                             int64_t it, const std::string& dir, AdamW* optimizer) {
  const int64_t window = options.window, frame_dim = options.tae.frame_dim;
  std::mt19937_64 rng(torch_impl::IterationSeed(options.seed, it, 0));
  at::Tensor batch = at::empty({options.batch, window, frame_dim});
  const int real_windows = DrawWindows(clips, real, options.real.share, rng, &batch);
  at::Tensor mu, logvar;
  tae.Encode(batch, &mu, &logvar);
  const at::Tensor z =
      SampleLatents(mu, logvar, torch_impl::IterationGenerator(options.seed, it, 1));
  const TaeLoss loss = ComputeLoss(batch, tae.Decode(z), mu, logvar, options.root_weight);
  const double total = loss.total.item<double>();
  if (!std::isfinite(total)) {
    throw training::NonFiniteLoss("tae", "the loss is not finite (" + std::to_string(total) + ")",
                                  it, dir);
  }
  training::StepResult step;
  step.learning_rate = training::TakeOptimizerStep(loss.total, options.learning_rate, it,
                                                   options.warmup, options.iterations, optimizer);
  step.losses = ReconstructionLosses(total, loss);
  step.losses["kl"] = loss.kl.item<double>();
  if (!real.empty()) step.losses["real_windows"] = real_windows;
  return step;
}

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
  const std::vector<const FloatArray*> clips = ClipsFillingWindow(data, options.window);
  if (clips.empty()) {
    throw std::runtime_error(options.dataset + ": no training clip has " +
                             std::to_string(options.window) + " frames or more");
  }
  const std::vector<FloatArray> real =
      ReadRealTrainingParts(options.real, data, options.window, options.tae.frame_dim);

  const std::string dir = (fs::path(options.work) / "tae").string();
  const nlohmann::json identity = TaeIdentity(options);
  training::Checkpoint checkpoint;
  const bool resumed = training::ResumeOrStart(
      dir, identity, CausalTae::ExpectedWeights(options.tae),
      [&] { return training::InitialTaeWeights(TaeOnly(options.tae), options.seed); }, &checkpoint);
  TensorMap parameters = torch_impl::ToParameters(checkpoint.weights);
  AdamW optimizer(parameters, {0.9, 0.99, 1e-8, options.weight_decay});
  if (resumed) optimizer.Load(checkpoint.optimizer, checkpoint.iteration);
  const CausalTae tae(options.tae, parameters);

  TrainingResult result;
  result.resumed_from = checkpoint.iteration;
  training::ProgressInterval reports;
  const int64_t stop = training::StopIteration(options.stop_at, options.iterations);
  for (int64_t it = checkpoint.iteration; it < stop; ++it) {
    const training::StepResult step = TaeStep(tae, clips, real, options, it, dir, &optimizer);
    result.losses = step.losses;
    result.loss_history.push_back(step.losses.at("total"));
    reports.Add(result.losses);
    const int64_t done = it + 1;
    if (training::IsDue(done, options.checkpoint_every, stop)) {
      training::WriteTrainingCheckpoint(dir, "tae", done, identity, result.losses, parameters,
                                        optimizer);
    }
    if (progress && training::IsDue(done, options.log_every, stop)) {
      reports.Report(progress, "tae", done, options.iterations, step.learning_rate);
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
      const at::Tensor sampled = SampleLatents(
          mu, logvar, torch_impl::IterationGenerator(options.seed, std::stoll(clip.id), 2));
      const FloatArray z = torch_impl::ToArray(sampled.squeeze(0));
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
  const auto fail = [](const std::string& what) { training::FailOption("decoder", what); };
  training::CheckFolders("decoder", o.dataset, o.work);
  if (o.iterations < 1 || o.batch < 1) fail("iterations and batch must be >= 1");
  CheckWindow("decoder", o.window, o.tae);
  if (!(o.learning_rate > 0)) fail("learning rate must be > 0");
  if (const std::string problem = RealClipMixProblem(o.real); !problem.empty()) fail(problem);
  training::CheckIntervals("decoder", o.warmup, o.checkpoint_every, o.log_every);
  if (!(std::isfinite(o.encoder_anchor) && o.encoder_anchor >= 0))
    fail("the encoder anchor must be >= 0 (0: the encoder stays frozen)");
  if (!(std::isfinite(o.position_weight) && o.position_weight >= 0))
    fail("the position weight must be >= 0 (0: no position term)");
  if (!(std::isfinite(o.path_weight) && o.path_weight >= 0))
    fail("the path weight must be >= 0 (0: no path term)");
}

nlohmann::json DecoderIdentity(const DecoderTuningOptions& o) {
  nlohmann::json identity = training::CommonIdentity(o, o.warmup);
  identity.update({{"window", o.window}, {"root_weight", o.root_weight}});
  identity.update(RealClipIdentity(o.real));
  // Only when the encoder trains: a frozen-encoder run keeps the identity it always had.
  if (o.encoder_anchor > 0) identity["encoder_anchor"] = o.encoder_anchor;
  if (o.position_weight > 0) identity["position_weight"] = o.position_weight;
  if (o.path_weight > 0) identity["path_weight"] = o.path_weight;
  return identity;
}

// WORK/model/model.safetensors, the model TrainAr wrote; std::runtime_error if there is none.
fs::path TrainedModelFile(const std::string& work) {
  const fs::path model_file = fs::path(work) / "model" / "model.safetensors";
  if (!fs::exists(model_file)) {
    throw std::runtime_error(model_file.string() +
                             ": no trained model (run kinema_train ar first)");
  }
  return model_file;
}

// The TAE's entries (tae.*) of a model's weights.
StateDict TaeEntries(const StateDict& weights) {
  StateDict tae;
  for (const auto& [name, tensor] : weights) {
    if (name.rfind("tae.", 0) == 0) tae.emplace(name, tensor);
  }
  return tae;
}

// Copies of `weights` that do not train.
TensorMap FrozenParameters(const StateDict& weights) {
  TensorMap frozen = torch_impl::ToParameters(weights);
  for (auto& [name, tensor] : frozen) tensor.requires_grad_(false);
  return frozen;
}

// `weights` with the entries of a resumed run's checkpoint (null: a fresh run) in their place.
StateDict WithCheckpointWeights(StateDict weights, const training::Checkpoint* resumed) {
  if (resumed) {
    for (const auto& [name, tensor] : resumed->weights) weights.at(name) = tensor;
  }
  return weights;
}

// The entries of `all` that the tuning trains: the decoder's, and the encoder's when
// `tune_encoder`; the others stop requiring gradients (the encoder is frozen).
TensorMap TunedEntries(TensorMap& all, bool tune_encoder) {
  TensorMap tuned;
  for (auto& [name, tensor] : all) {
    if (IsDecoderWeight(name) || tune_encoder) {
      tuned.emplace(name, tensor);
    } else {
      tensor.requires_grad_(false);
    }
  }
  return tuned;
}

// A decoder tuning's networks and the fixed parts of its loss: the encoder as the AR model
// learnt its latents (the anchor of an encoder that trains), the TAE being tuned with its
// optimizer, the end latent of the mean pose before tuning and the data set's statistics.
class DecoderTuning {
 public:
  // `tae_weights`: the model's tae.* entries; `resumed`: the run's checkpoint if it resumes (null:
  // a fresh run); `data`: the training set, whose statistics undo the normalisation.
  DecoderTuning(const DecoderTuningOptions& options, const TrainingSet& data,
                const StateDict& tae_weights, const training::Checkpoint* resumed)
      : options_(options),
        tune_encoder_(options.encoder_anchor > 0),
        original_(FrozenParameters(tae_weights)),
        anchor_(options.tae, original_),
        all_(torch_impl::ToParameters(WithCheckpointWeights(tae_weights, resumed))),
        tuned_(TunedEntries(all_, tune_encoder_)),
        optimizer_(tuned_, {0.9, 0.99, 1e-8, 0.0}),
        tae_(options.tae, all_) {
    if (resumed) optimizer_.Load(resumed->optimizer, resumed->iteration);
    const int64_t frame_dim = options.tae.frame_dim;
    // Four frames of the mean pose: their encoding is the model's end latent.
    mean_pose_ = at::zeros({1, options.tae.frames_per_latent(), frame_dim});
    {
      at::NoGradGuard frozen;
      anchor_.Encode(mean_pose_, &end_mu_, &end_logvar_);
    }
    scale_ = at::tensor(data.std).reshape({1, 1, frame_dim});
    offset_ = at::tensor(data.mean).reshape({1, 1, frame_dim});
  }

  const TensorMap& tuned() const { return tuned_; }
  const AdamW& optimizer() const { return optimizer_; }

  // One step at 0-based iteration `it` on windows of `clips` and `real`. Throws for a non-finite
  // loss, naming the checkpoint folder `dir`.
  training::StepResult Step(const std::vector<const FloatArray*>& clips,
                            const std::vector<FloatArray>& real, int64_t it,
                            const std::string& dir) {
    std::mt19937_64 rng(torch_impl::IterationSeed(options_.seed, it, 0));
    at::Tensor batch = at::empty({options_.batch, options_.window, options_.tae.frame_dim});
    std::vector<bool> is_real;
    const int real_windows = DrawWindows(clips, real, options_.real.share, rng, &batch, &is_real);
    at::Tensor mu, logvar, anchored;
    Encode(batch, is_real, &mu, &logvar, &anchored);
    const at::Tensor z =
        SampleLatents(mu, logvar, torch_impl::IterationGenerator(options_.seed, it, 1));
    const at::Tensor prediction = tae_.Decode(z);
    const TaeLoss loss = ComputeLoss(batch, prediction, mu, logvar, options_.root_weight);
    at::Tensor trained = loss.reconstruction + options_.root_weight * loss.root;
    if (tune_encoder_) trained = trained + loss.kl + options_.encoder_anchor * anchored;
    const WorldTerms world = AddWorldTerms(prediction, batch, &trained);
    const double total = trained.item<double>();
    if (!std::isfinite(total)) {
      throw training::NonFiniteLoss("decoder", "the loss is not finite", it, dir);
    }
    training::StepResult step;
    step.learning_rate = training::TakeOptimizerStep(
        trained, options_.learning_rate, it, options_.warmup, options_.iterations, &optimizer_);
    step.losses = ReconstructionLosses(total, loss);
    step.losses["real_windows"] = real_windows;
    if (tune_encoder_) step.losses["anchor"] = anchored.item<double>();
    if (options_.position_weight > 0) step.losses["positions"] = world.positions.item<double>();
    if (options_.path_weight > 0) step.losses["path"] = world.path.item<double>();
    return step;
  }

  // The end latent of the tuned encoder as `model` (the model's weights) stores it, its matrices
  // rounded as they were, written to `path`; returns how far it moved from the one before.
  double WriteEndLatent(const StateDict& model, const std::string& path) const {
    at::NoGradGuard frozen;
    const CausalTae tuned_tae(options_.tae, torch_impl::ToParameters(TaeEntries(model)));
    at::Tensor mu, logvar;
    tuned_tae.Encode(mean_pose_, &mu, &logvar);
    const FloatArray end = torch_impl::ToArray(mu.reshape({1, options_.tae.latent_dim}));
    WriteNpy(path, end.shape, end.values);
    return (mu.reshape({-1}) - end_mu_.reshape({-1})).norm().item<double>();
  }

 private:
  // The position and path terms of a step (undefined where their weight is 0).
  struct WorldTerms {
    at::Tensor positions, path;
  };

  // Encodes `batch` into `mu` and `logvar`: with gradients and the anchor term `anchored` when
  // the encoder trains, frozen otherwise.
  void Encode(const at::Tensor& batch, const std::vector<bool>& is_real, at::Tensor* mu,
              at::Tensor* logvar, at::Tensor* anchored) const {
    if (tune_encoder_) {
      tae_.Encode(batch, mu, logvar);
      *anchored = EncoderAnchorLoss(tae_, anchor_, batch, *mu, *logvar, is_real, mean_pose_,
                                    end_mu_, end_logvar_);
    } else {
      at::NoGradGuard frozen;
      tae_.Encode(batch, mu, logvar);
    }
  }

  // Adds the weighted position term and then the path term (each where its weight is > 0) of
  // the de-normalised `prediction` against `batch` to `trained`, and returns them.
  WorldTerms AddWorldTerms(const at::Tensor& prediction, const at::Tensor& batch,
                           at::Tensor* trained) const {
    WorldTerms terms;
    if (!(options_.position_weight > 0 || options_.path_weight > 0)) return terms;
    const at::Tensor predicted = prediction * scale_ + offset_, truth = batch * scale_ + offset_;
    if (options_.position_weight > 0) {
      terms.positions = OptimalSigmaNll(WindowPositions(predicted), WindowPositions(truth));
      *trained = *trained + options_.position_weight * terms.positions;
    }
    if (options_.path_weight > 0) {
      terms.path = OptimalSigmaNll(WindowRootPath(predicted), WindowRootPath(truth));
      *trained = *trained + options_.path_weight * terms.path;
    }
    return terms;
  }

  const DecoderTuningOptions& options_;
  const bool tune_encoder_;
  const TensorMap original_;
  const CausalTae anchor_;
  TensorMap all_;
  const TensorMap tuned_;  // the decoder's entries, and the encoder's when it trains
  AdamW optimizer_;
  const CausalTae tae_;
  at::Tensor mean_pose_, end_mu_, end_logvar_;  // [1, frames_per_latent, frame_dim], its latent
  at::Tensor scale_, offset_;                   // [1, 1, frame_dim]: the data set's std, mean
};

// Writes the tuned entries back into `model` (each in the precision it was stored in) and the
// model to `model_file`.
void WriteTunedModel(const TensorMap& tuned, int64_t iterations, const fs::path& model_file,
                     StateDict* model) {
  for (const auto& [name, tensor] : torch_impl::ToStateDict(tuned)) {
    TensorData& target = model->at(name);
    target = target.dtype() == DType::kFloat16 ? torch_impl::ToFloat16(tensor) : tensor;
  }
  WriteSafetensors(model_file.string(), *model,
                   {{"format", "kinema-trained"}, {"decoder_tuned", std::to_string(iterations)}});
}

}  // namespace

TrainingResult TuneDecoder(const DecoderTuningOptions& options, const ProgressCallback& progress) {
  CheckOptions(options);
  ApplyTorchRuntime({options.threads});
  const fs::path model_file = TrainedModelFile(options.work);
  TrainingSetOptions read;
  read.max_clips = options.max_clips;
  const TrainingSet data = ReadTrainingSet(options.dataset, read, options.tae.frame_dim);
  const std::vector<const FloatArray*> clips = ClipsFillingWindow(data, options.window);
  if (clips.empty()) throw std::runtime_error(options.dataset + ": no clip fills a window");
  const std::vector<FloatArray> real =
      ReadRealTrainingParts(options.real, data, options.window, options.tae.frame_dim);

  StateDict stored = ReadSafetensors(model_file.string());
  const StateDict tae_weights = TaeEntries(stored);
  CheckWeights(tae_weights, CausalTae::ExpectedWeights(options.tae), model_file.string());

  const std::string dir = (fs::path(options.work) / "decoder").string();
  const nlohmann::json identity = DecoderIdentity(options);
  training::Checkpoint checkpoint;
  const bool resumed = training::ResumeRun(dir, identity, &checkpoint);
  DecoderTuning tuning(options, data, tae_weights, resumed ? &checkpoint : nullptr);

  TrainingResult result;
  result.resumed_from = checkpoint.iteration;
  training::ProgressInterval reports;
  for (int64_t it = checkpoint.iteration; it < options.iterations; ++it) {
    const training::StepResult step = tuning.Step(clips, real, it, dir);
    result.losses = step.losses;
    result.loss_history.push_back(step.losses.at("total"));
    reports.Add(result.losses);
    const int64_t done = it + 1;
    if (training::IsDue(done, options.checkpoint_every, options.iterations)) {
      training::WriteTrainingCheckpoint(dir, "decoder", done, identity, result.losses,
                                        tuning.tuned(), tuning.optimizer());
    }
    if (progress && training::IsDue(done, options.log_every, options.iterations)) {
      reports.Report(progress, "decoder", done, options.iterations, step.learning_rate);
    }
  }

  WriteTunedModel(tuning.tuned(), options.iterations, model_file, &stored);
  if (options.encoder_anchor > 0) {
    result.losses["end_latent_shift"] = tuning.WriteEndLatent(
        stored, (fs::path(options.work) / "model" / "end_latent.npy").string());
  }
  result.iterations = std::max(options.iterations, checkpoint.iteration);
  result.output = model_file.string();
  return result;
}

}  // namespace kinema::model
