// The AR trainer (model/training/ar_training.h): the diffusion loss with the Two-Forward scheme, on
// TrainableAr; writes the trained model folder.
#include "model/training/ar_training.h"

#include <ATen/ATen.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <stdexcept>

#include "model/checkpoint/safetensors.h"
#include "model/motion/npy.h"
#include "model/random_model.h"
#include "model/sampling/ddpm.h"
#include "model/text/hashing_text_encoder.h"
#include "model/torch/motionstreamer.h"
#include "model/torch/torch_runtime.h"
#include "model/training/checkpoint.h"
#include "model/training/initial_weights.h"
#include "model/training/progress.h"
#include "model/training/trainable_ar.h"
#include "model/training/training_data.h"
#include "model/training/training_loop.h"
#include "model/training/training_util.h"

namespace kinema::model {
namespace {

namespace fs = std::filesystem;
using torch_impl::AdamW;
using torch_impl::TensorMap;
using torch_impl::TrainableAr;

constexpr double kFramesPerSecond = 30.0;

// One training sequence source: a clip's latents and one caption with the latents it covers.
struct CaptionedSpan {
  int clip = 0;       // index into the clips' latents
  int caption = 0;    // index into the caption features
  int64_t begin = 0;  // latent range [begin, end) the caption describes
  int64_t end = 0;
};

struct ArData {
  std::vector<FloatArray> latents;  // per clip [n, latent_dim]
  std::vector<CaptionedSpan> spans;
  std::vector<int> later_spans;   // indices of the spans that follow other motion (begin > 0)
  at::Tensor features;            // [captions, text_dim]
  at::Tensor empty_feature;       // [text_dim]
  std::vector<float> end_latent;  // [latent_dim]
};

FloatArray ReadLatents(const std::string& path, int latent_dim) {
  const NpyArray array = ReadNpy(path);
  if (array.shape.size() != 2 || array.shape[1] != latent_dim || array.shape[0] < 1) {
    throw std::runtime_error(path + ": expected latents [n, " + std::to_string(latent_dim) +
                             "] (was the TAE trained with another latent size?)");
  }
  return FloatArray(array.shape, array.ToFloats());
}

ArData LoadArData(const ArTrainingOptions& o, const TextEncoder& encoder) {
  const fs::path latents = fs::path(o.work) / "latents";
  if (!fs::exists(latents / "end_latent.npy")) {
    throw std::runtime_error(latents.string() +
                             ": no extracted latents (run kinema_train latents first)");
  }
  const int latent_dim = o.model.tae.latent_dim;
  const int fpl = o.model.tae.frames_per_latent();
  ArData data;
  data.end_latent = ReadLatents((latents / "end_latent.npy").string(), latent_dim).values;
  TrainingSetOptions read;
  read.read_motions = false;
  read.max_clips = o.max_clips;
  const TrainingSet set = ReadTrainingSet(o.dataset, read, o.model.tae.frame_dim);
  std::map<std::string, int> caption_index;
  std::vector<float> features;
  for (const TrainingClip& clip : set.clips) {
    const fs::path path = latents / (clip.id + ".npy");
    if (!fs::exists(path)) continue;  // too short to encode
    const int c = static_cast<int>(data.latents.size());
    data.latents.push_back(ReadLatents(path.string(), latent_dim));
    const int64_t n = data.latents.back().dim(0);
    for (const ClipCaption& caption : clip.captions) {
      CaptionedSpan span{c, 0, 0, n};
      if (caption.to_seconds > caption.from_seconds) {
        span.begin = std::clamp<int64_t>(
            static_cast<int64_t>(std::lround(caption.from_seconds * kFramesPerSecond / fpl)), 0, n);
        span.end = std::clamp<int64_t>(
            static_cast<int64_t>(std::lround(caption.to_seconds * kFramesPerSecond / fpl)), 0, n);
      }
      if (span.end - span.begin < 1) continue;
      const auto [it, added] =
          caption_index.emplace(caption.text, static_cast<int>(caption_index.size()));
      if (added) {
        const std::vector<float> f = encoder.Encode(caption.text);
        features.insert(features.end(), f.begin(), f.end());
      }
      span.caption = it->second;
      if (span.begin > 0) data.later_spans.push_back(static_cast<int>(data.spans.size()));
      data.spans.push_back(span);
    }
  }
  if (data.spans.empty()) throw std::runtime_error(o.dataset + ": no captioned training latents");
  data.features =
      at::tensor(features, at::kFloat).reshape({static_cast<int64_t>(caption_index.size()), -1});
  data.empty_feature = at::tensor(encoder.Encode(""), at::kFloat);
  return data;
}

void CheckOptions(const ArTrainingOptions& o) {
  const auto fail = [](const std::string& what) { training::FailOption("ar", what); };
  training::CheckFolders("ar", o.dataset, o.work);
  if (o.iterations < 1) fail("iterations must be >= 1");
  if (o.batch < 1) fail("batch must be >= 1");
  if (o.head_repeat < 1) fail("head_repeat must be >= 1");
  if (o.max_latents < 0 || o.max_latents > o.model.transformer.block_size - 1)
    fail("max_latents must lie in [0, block_size - 1]");
  if (!(o.learning_rate > 0)) fail("learning rate must be > 0");
  if (!(o.text_dropout >= 0 && o.text_dropout <= 1)) fail("text dropout must lie in [0, 1]");
  if (!(o.two_forward_max >= 0 && o.two_forward_max <= 1))
    fail("the Two-Forward share must lie in [0, 1]");
  if (!(o.context_share >= 0 && o.context_share <= 1)) fail("the context share must lie in [0, 1]");
  if (!(o.end_share >= 0 && o.end_share <= 1)) fail("the end share must lie in [0, 1]");
  if (!(o.later_span_share >= 0 && o.later_span_share <= 1))
    fail("the later-caption share must lie in [0, 1]");
  if (!(o.end_weight > 0 && o.end_weight <= 100)) fail("the end weight must lie in (0, 100]");
  if (!(o.switch_weight > 0 && o.switch_weight <= 100))
    fail("the switch weight must lie in (0, 100]");
  if (o.switch_latents < 1) fail("switch_latents must be >= 1");
  training::CheckIntervals("ar", o.warmup, o.checkpoint_every, o.log_every);
  if (o.model.transformer.text_dim != 768 && o.text_encoder_file.empty())
    fail("the built-in text encoder gives 768 values; the config's text_dim is " +
         std::to_string(o.model.transformer.text_dim));
}

nlohmann::json ArIdentity(const ArTrainingOptions& o, int64_t warmup) {
  const ModelConfig& c = o.model;
  nlohmann::json identity = training::CommonIdentity(o, warmup);
  identity.update({{"latent_dim", c.tae.latent_dim},
                   {"block_size", c.transformer.block_size},
                   {"layers", c.transformer.layers},
                   {"heads", c.transformer.heads},
                   {"embed_dim", c.transformer.embed_dim},
                   {"text_dim", c.transformer.text_dim},
                   {"mlp_hidden", c.transformer.ResolvedMlpHidden()},
                   {"head_width", c.head.width},
                   {"head_blocks", c.head.blocks},
                   {"train_steps", c.diffusion.train_steps},
                   {"max_latents", o.max_latents},
                   {"head_repeat", o.head_repeat},
                   {"weight_decay", o.weight_decay},
                   {"text_dropout", o.text_dropout},
                   {"two_forward_max", o.two_forward_max},
                   {"context_share", o.context_share},
                   {"end_share", o.end_share},
                   {"later_span_share", o.later_span_share}});
  // Only when weighted: a run with the published loss keeps the identity it always had.
  if (o.end_weight != 1.0) identity["end_weight"] = o.end_weight;
  if (o.switch_weight != 1.0) {
    identity["switch_weight"] = o.switch_weight;
    identity["switch_latents"] = o.switch_latents;
  }
  return identity;
}

// One step's batch: inputs, targets and which positions count.
struct ArBatch {
  at::Tensor text;     // [B, text_dim]
  at::Tensor inputs;   // [B, L, latent_dim] (zero padded)
  at::Tensor targets;  // [B, L + 1, latent_dim]: position i's target latent
  at::Tensor valid;    // [B, L + 1] bool
  // [B, L + 1] float: each target's loss weight, end_weight for the end latent, switch_weight
  // for the first switch_latents targets of a caption after context latents of the motion
  // before it (where only the new text tells what comes next), 1 otherwise
  at::Tensor weight;
};

ArBatch MakeBatch(const ArData& data, const ArTrainingOptions& o, int max_latents,
                  std::mt19937_64& rng) {
  const int latent_dim = o.model.tae.latent_dim;
  struct Pick {
    const CaptionedSpan* span;
    int64_t start, count;  // the window: latents [start, start + count) of the clip
    bool empty_text;
  };
  std::vector<Pick> picks;
  int64_t longest = 0;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int b = 0; b < o.batch; ++b) {
    const bool later =
        !data.later_spans.empty() && o.later_span_share > 0 && unit(rng) < o.later_span_share;
    const CaptionedSpan& span = later
                                    ? data.spans[data.later_spans[rng() % data.later_spans.size()]]
                                    : data.spans[rng() % data.spans.size()];
    const TrainingWindow w =
        ChooseTrainingWindow(span.begin, span.end, max_latents, o.context_share, o.end_share, rng);
    picks.push_back({&span, w.start, w.count, unit(rng) < o.text_dropout});
    longest = std::max(longest, w.count);
  }
  ArBatch batch;
  batch.inputs = at::zeros({o.batch, longest, latent_dim});
  batch.targets = at::zeros({o.batch, longest + 1, latent_dim});
  batch.valid = at::zeros({o.batch, longest + 1}, at::kBool);
  batch.weight = at::ones({o.batch, longest + 1});
  std::vector<at::Tensor> texts;
  float* inputs = batch.inputs.data_ptr<float>();
  float* targets = batch.targets.data_ptr<float>();
  bool* valid = batch.valid.data_ptr<bool>();
  float* weight = batch.weight.data_ptr<float>();
  for (int b = 0; b < o.batch; ++b) {
    const Pick& p = picks[b];
    const FloatArray& z = data.latents[p.span->clip];
    texts.push_back(p.empty_text ? data.empty_feature : data.features[p.span->caption]);
    for (int64_t i = 0; i < p.count; ++i) {
      std::copy_n(z.values.data() + (p.start + i) * latent_dim, latent_dim,
                  inputs + (b * longest + i) * latent_dim);
    }
    // Output i (after the text and i latents) predicts latent start + i; after the span's last
    // latent comes the end latent. Latents before the span are context: no target.
    for (int64_t i = 0; i <= p.count; ++i) {
      const int64_t source = p.start + i;
      if (source > p.span->end) break;
      if (source < p.span->begin) continue;
      const float* target =
          source < p.span->end ? z.values.data() + source * latent_dim : data.end_latent.data();
      std::copy_n(target, latent_dim, targets + (b * (longest + 1) + i) * latent_dim);
      valid[b * (longest + 1) + i] = true;
      const bool end = source == p.span->end;
      const bool switched = p.start < p.span->begin && source < p.span->begin + o.switch_latents;
      weight[b * (longest + 1) + i] = static_cast<float>(1.0 + (end ? o.end_weight - 1.0 : 0.0) +
                                                         (switched ? o.switch_weight - 1.0 : 0.0));
    }
  }
  batch.text = at::stack(texts);
  return batch;
}

// The diffusion loss of the head on conditions c [N, D] and targets x0 [N, latent], each row
// repeated `repeat` times with its own step and noise; with row weights [N] (undefined: all 1)
// the weighted mean over the rows.
at::Tensor DiffusionLoss(const TrainableAr& model, const at::Tensor& c, const at::Tensor& x0,
                         const at::Tensor& weights, int repeat, const at::Tensor& sqrt_abar,
                         const at::Tensor& sqrt_1m_abar, const at::Generator& generator) {
  const at::Tensor cr = c.repeat({repeat, 1});
  const at::Tensor xr = x0.repeat({repeat, 1});
  const int64_t n = xr.size(0);
  const at::Tensor t = at::randint(0, sqrt_abar.size(0), {n}, generator, at::kLong);
  const at::Tensor noise = at::randn(xr.sizes(), generator);
  const at::Tensor xt = sqrt_abar.index_select(0, t).unsqueeze(1) * xr +
                        sqrt_1m_abar.index_select(0, t).unsqueeze(1) * noise;
  const at::Tensor squares = (model.Head(xt, t, cr) - noise).pow(2);
  if (!weights.defined()) return squares.mean();
  const at::Tensor w = weights.repeat({repeat});
  return (squares.mean(1) * w).sum() / w.sum();
}

// The diffusion schedule of training as float32 tensors [train_steps]: sqrt(alpha_bar) and
// sqrt(1 - alpha_bar) of each step.
struct NoiseLevels {
  at::Tensor sqrt_abar, sqrt_1m_abar;
};
NoiseLevels TrainingNoiseLevels(int train_steps) {
  const DdpmSchedule schedule = MakeCosineSchedule(train_steps, train_steps);
  return {at::tensor(schedule.sqrt_alphas_cumprod, at::kDouble).to(at::kFloat),
          at::tensor(schedule.sqrt_one_minus_alphas_cumprod, at::kDouble).to(at::kFloat)};
}

// Two-Forward's share of replaced input latents at 0-based iteration `it`: ramped up from 0 to
// `two_forward_max` over training with a cosine.
double TwoForwardShare(double two_forward_max, int64_t it, int64_t iterations) {
  const double progress_share = static_cast<double>(it) / iterations;
  return two_forward_max * 0.5 * (1.0 - std::cos(M_PI * progress_share));
}

// Two-Forward: replaces a share `replace` of the batch's input latents by the model's own x0
// predictions from a gradient-free first pass, its steps, noise and choice from `generator`.
void ReplaceByOwnPredictions(const TrainableAr& model, const NoiseLevels& levels, double replace,
                             const at::Generator& generator, ArBatch* batch) {
  at::NoGradGuard no_grad;
  const int64_t length = batch->inputs.size(1);
  const at::Tensor c = model.Transformer(batch->text, batch->inputs).narrow(1, 0, length);
  // The inputs themselves (not the targets, which context latents do not have).
  const at::Tensor x0 = batch->inputs;
  const int64_t n = batch->inputs.size(0) * length;
  const at::Tensor t = at::randint(0, levels.sqrt_abar.size(0), {n}, generator, at::kLong);
  const at::Tensor noise = at::randn({n, x0.size(2)}, generator);
  const at::Tensor a = levels.sqrt_abar.index_select(0, t).unsqueeze(1);
  const at::Tensor s = levels.sqrt_1m_abar.index_select(0, t).unsqueeze(1);
  const at::Tensor xt = a * x0.reshape({n, -1}) + s * noise;
  const at::Tensor eps = model.Head(xt, t, c.reshape({n, -1}));
  const at::Tensor predicted = ((xt - s * eps) / a).reshape(batch->inputs.sizes());
  const at::Tensor chosen = at::rand({batch->inputs.size(0), length, 1}, generator).lt(replace);
  batch->inputs = at::where(chosen, predicted, batch->inputs);
}

// The diffusion loss of the batch's valid targets, weighted where end_weight or switch_weight
// are set, the head's steps and noise from `generator`.
at::Tensor BatchLoss(const TrainableAr& model, const ArBatch& batch, const ArTrainingOptions& o,
                     const NoiseLevels& levels, const at::Generator& generator) {
  const at::Tensor c = model.Transformer(batch.text, batch.inputs);
  const at::Tensor mask = batch.valid.reshape({-1});
  const at::Tensor rows = mask.nonzero().squeeze(1);
  at::Tensor weights;  // undefined: the published, unweighted loss
  if (o.end_weight != 1.0 || o.switch_weight != 1.0) {
    weights = batch.weight.reshape({-1}).index_select(0, rows);
  }
  return DiffusionLoss(model, c.reshape({-1, c.size(2)}).index_select(0, rows),
                       batch.targets.reshape({-1, batch.targets.size(2)}).index_select(0, rows),
                       weights, o.head_repeat, levels.sqrt_abar, levels.sqrt_1m_abar, generator);
}

// One step of the AR model at 0-based iteration `it`, with `replace` of the input latents
// replaced (Two-Forward). Returns the diffusion loss and the learning rate; throws for a
// non-finite loss, naming the checkpoint folder `dir`.
training::StepResult ArStep(const TrainableAr& model, const ArData& data,
                            const ArTrainingOptions& options, const NoiseLevels& levels,
                            int max_latents, int64_t warmup, double replace, int64_t it,
                            const std::string& dir, AdamW* optimizer) {
  std::mt19937_64 rng(torch_impl::IterationSeed(options.seed, it, 0));
  ArBatch batch = MakeBatch(data, options, max_latents, rng);
  if (replace > 0 && batch.inputs.size(1) > 0) {
    ReplaceByOwnPredictions(model, levels, replace,
                            torch_impl::IterationGenerator(options.seed, it, 1), &batch);
  }
  const at::Tensor loss =
      BatchLoss(model, batch, options, levels, torch_impl::IterationGenerator(options.seed, it, 2));
  const double value = loss.item<double>();
  if (!std::isfinite(value)) {
    throw training::NonFiniteLoss("ar", "the loss is not finite (" + std::to_string(value) + ")",
                                  it, dir);
  }
  training::StepResult step;
  step.learning_rate = training::TakeOptimizerStep(loss, options.learning_rate, it, warmup,
                                                   options.iterations, optimizer);
  step.losses = {{"diffusion", value}};
  return step;
}

// The text encoder the model is trained with: the file's, or the built-in defaults. Throws
// std::invalid_argument when it does not give text_dim values.
std::shared_ptr<const HashingTextEncoder> LoadTextEncoder(const ArTrainingOptions& options) {
  const std::shared_ptr<const HashingTextEncoder> encoder =
      options.text_encoder_file.empty()
          ? std::make_shared<HashingTextEncoder>(DefaultHashingTextEncoderConfig())
          : HashingTextEncoder::Load(options.text_encoder_file);
  if (encoder->dim() != options.model.transformer.text_dim) {
    throw std::invalid_argument("kinema_train ar: the text encoder gives " +
                                std::to_string(encoder->dim()) + " values, text_dim is " +
                                std::to_string(options.model.transformer.text_dim));
  }
  return encoder;
}

// The config the trained model ships with: its streams attend to no more latents than the
// training windows held, and an appended prompt keeps the context the sizes file sets or, if it
// sets none, as much as the context windows gave it (up to half a window).
ModelConfig TrainedConfig(const ArTrainingOptions& o) {
  ModelConfig c = o.model;
  const int block_latents = c.transformer.block_size - 1;
  const int trained = o.max_latents > 0 ? static_cast<int>(o.max_latents) : block_latents;
  c.transformer.window_latents = trained < block_latents ? trained : 0;
  const int configured = o.model.transformer.append_context_latents;
  c.transformer.append_context_latents = configured > 0        ? std::min(configured, trained)
                                         : o.context_share > 0 ? std::max(1, trained / 2)
                                                               : 0;
  return c;
}

std::string WriteModelFolder(const ArTrainingOptions& o, const TensorMap& parameters,
                             const HashingTextEncoder& encoder) {
  const fs::path latents = fs::path(o.work) / "latents";
  const fs::path out = fs::path(o.work) / "model";
  fs::create_directories(out);
  StateDict all = ReadSafetensors((latents / "tae.safetensors").string());
  const StateDict ar = torch_impl::ToStateDict(parameters);
  all.insert(ar.begin(), ar.end());
  if (o.float16_export) torch_impl::RoundAsShipped(&all);
  WriteSafetensors((out / "model.safetensors").string(), all, {{"format", "kinema-trained"}});
  for (const char* name : {"mean.npy", "std.npy", "end_latent.npy"}) {
    fs::copy_file(latents / name, out / name, fs::copy_options::overwrite_existing);
  }
  encoder.Save((out / "text_encoder.json").string());
  const ModelFiles files = {"model.safetensors", "model.safetensors", "mean.npy", "std.npy",
                            "end_latent.npy"};
  const std::string path = (out / "model.yaml").string();
  std::ofstream yaml(path);
  yaml << "# Trained by kinema_train (model/training/ar_training.h) from " << o.dataset << "\n"
       << ModelConfigYaml(TrainedConfig(o), files, {"hashing", "text_encoder.json"});
  if (!yaml) throw std::runtime_error(path + ": cannot write the model config");
  return path;
}

}  // namespace

TrainingResult TrainAr(const ArTrainingOptions& options, const ProgressCallback& progress) {
  CheckOptions(options);
  options.model.Validate();
  ApplyTorchRuntime({options.threads});
  const std::shared_ptr<const HashingTextEncoder> encoder = LoadTextEncoder(options);
  const ArData data = LoadArData(options, *encoder);
  const int max_latents =
      options.max_latents > 0 ? options.max_latents : options.model.transformer.block_size - 1;
  const int64_t warmup = options.warmup > 0 ? options.warmup : options.iterations / 10;

  const std::string dir = (fs::path(options.work) / "ar").string();
  const nlohmann::json identity = ArIdentity(options, warmup);
  training::Checkpoint checkpoint;
  const bool resumed = training::ResumeOrStart(
      dir, identity, MotionStreamer::ExpectedTransformerWeights(options.model),
      [&] { return training::InitialArWeights(options.model, options.seed); }, &checkpoint);
  TensorMap parameters = torch_impl::ToParameters(checkpoint.weights);
  AdamW optimizer(parameters, {0.9, 0.99, 1e-8, options.weight_decay});
  if (resumed) optimizer.Load(checkpoint.optimizer, checkpoint.iteration);
  const TrainableAr model(options.model, parameters);
  const NoiseLevels levels = TrainingNoiseLevels(options.model.diffusion.train_steps);

  TrainingResult result;
  result.resumed_from = checkpoint.iteration;
  training::ProgressInterval reports;
  const int64_t stop = training::StopIteration(options.stop_at, options.iterations);
  for (int64_t it = checkpoint.iteration; it < stop; ++it) {
    const double replace = TwoForwardShare(options.two_forward_max, it, options.iterations);
    const training::StepResult step =
        ArStep(model, data, options, levels, max_latents, warmup, replace, it, dir, &optimizer);
    const double value = step.losses.at("diffusion");
    result.losses = {{"diffusion", value}, {"two_forward_share", replace}};
    result.loss_history.push_back(value);
    reports.Add(step.losses);
    const int64_t done = it + 1;
    if (training::IsDue(done, options.checkpoint_every, stop)) {
      training::WriteTrainingCheckpoint(dir, "ar", done, identity, step.losses, parameters,
                                        optimizer);
    }
    if (progress && training::IsDue(done, options.log_every, stop)) {
      reports.Report(progress, "ar", done, options.iterations, step.learning_rate,
                     {{"two_forward_share", replace}});
    }
  }
  result.iterations = std::max(stop, checkpoint.iteration);
  result.output = result.iterations >= options.iterations
                      ? WriteModelFolder(options, parameters, *encoder)
                      : dir;
  return result;
}

FloatArray TrainingTransformerForward(const ModelConfig& config, const StateDict& weights,
                                      const FloatArray& text, const FloatArray& latents) {
  at::NoGradGuard no_grad;
  const torch_impl::TrainableAr model(config, torch_impl::ToParameters(weights));
  return torch_impl::ToArray(
      model.Transformer(torch_impl::FromArray(text), torch_impl::FromArray(latents)));
}

FloatArray TrainingHeadForward(const ModelConfig& config, const StateDict& weights,
                               const FloatArray& x, const std::vector<int64_t>& t,
                               const FloatArray& c) {
  at::NoGradGuard no_grad;
  const torch_impl::TrainableAr model(config, torch_impl::ToParameters(weights));
  return torch_impl::ToArray(
      model.Head(torch_impl::FromArray(x), at::tensor(t, at::kLong), torch_impl::FromArray(c)));
}

}  // namespace kinema::model
