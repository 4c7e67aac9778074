// MotionStreamer: loading, the component API and the LibTorch MotionStream.
#include "model/torch/motionstreamer.h"

#include <ATen/ATen.h>
#include <c10/core/InferenceMode.h>

#include <chrono>
#include <cmath>
#include <mutex>
#include <optional>
#include <stdexcept>

#include "model/checkpoint/safetensors.h"
#include "model/checkpoint/weights.h"
#include "model/motion/npy.h"
#include "model/sampling/latent_sampler.h"
#include "model/torch/ar_transformer.h"
#include "model/torch/causal_tae.h"
#include "model/torch/diffusion_head.h"
#include "model/torch/tensor_util.h"
#include "model/torch/torch_runtime.h"

namespace kinema::model {

using torch_impl::ArTransformer;
using torch_impl::CausalTae;
using torch_impl::DiffusionHead;

namespace {

constexpr char kTaePrefix[] = "tae.";

double Milliseconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - since)
      .count();
}

void RequireShape(const FloatArray& a, const std::vector<int64_t>& shape, const std::string& what) {
  if (a.shape != shape) {
    throw std::invalid_argument(what + ": expected shape " + ShapeString(shape) + ", got " +
                                ShapeString(a.shape));
  }
}

bool AllFinite(const float* v, size_t n) {
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) return false;
  }
  return true;
}

// One of the two parts of the weights. A safetensors file may hold both: the TAE is its tae.*
// keys, the AR model the others.
StateDict ReadPart(const std::string& path, bool tae) {
  if (path.empty()) {
    throw WeightsError(std::string("model files: the ") + (tae ? "TAE" : "transformer") +
                       " weights path is empty");
  }
  if (DetectWeightsFormat(path) != WeightsFormat::kSafetensors) {
    StateDict part = ReadWeights(path, tae ? "net" : "trans");
    return tae ? part : StripModulePrefix(part, path);
  }
  StateDict all = StripModulePrefix(ReadSafetensors(path), path);
  StateDict part;
  for (auto& [name, tensor] : all) {
    if ((name.rfind(kTaePrefix, 0) == 0) == tae) part.emplace(name, std::move(tensor));
  }
  return part;
}

std::vector<double> ReadStats(const std::string& path, int frame_dim, const char* what) {
  if (path.empty()) throw NpyError(std::string("model files: the ") + what + " path is empty");
  const NpyArray array = ReadNpy(path);
  if (array.element_count() != frame_dim) {
    throw NpyError(path + ": the " + what + " has " + std::to_string(array.element_count()) +
                   " values, the model's frames have " + std::to_string(frame_dim));
  }
  std::vector<double> values = array.ToDoubles();
  for (double v : values) {
    if (!std::isfinite(v)) throw NpyError(path + ": the " + what + " holds a non-finite value");
  }
  return values;
}

}  // namespace

struct MotionStreamer::Impl {
  // Consumes `trans_weights` (entries are released as they are converted).
  Impl(const ModelConfig& c, const StateDict& tae_weights, StateDict* trans_weights)
      : config(c), tae(c.tae, tae_weights), transformer(c, trans_weights), head(c, trans_weights) {}

  ModelConfig config;
  CausalTae tae;
  ArTransformer transformer;
  DiffusionHead head;
  std::vector<double> mean, std;  // [frame_dim]
  std::vector<float> end_latent;  // [latent_dim]
  std::shared_ptr<const TextEncoder> text_encoder;
  std::vector<float> empty_feature;  // [text_dim]

  // Batched denoisers for NextBatch: one per concurrent call and sampler timesteps, kept for
  // reuse (their buffers grow to the largest batch). A cache, not model state.
  mutable std::mutex pool_mutex;
  mutable std::vector<std::unique_ptr<torch_impl::BatchHeadDenoiser>> pool;

  // The features of the parts the text encoder plans for `prompt` (at least one).
  std::vector<std::vector<float>> EncodeParts(const std::string& prompt) const {
    std::vector<std::vector<float>> parts;
    for (const std::string& part : text_encoder->Plan(prompt).parts) {
      parts.push_back(EncodeText(part));
    }
    if (parts.empty()) parts.push_back(EncodeText(prompt));
    return parts;
  }

  std::vector<float> EncodeText(const std::string& prompt) const {
    std::vector<float> feature = text_encoder->Encode(prompt);
    if (static_cast<int>(feature.size()) != config.transformer.text_dim) {
      throw TextEncoderError("text encoder " + text_encoder->name() + " gave " +
                             std::to_string(feature.size()) + " values for '" + prompt +
                             "', the model expects " + std::to_string(config.transformer.text_dim));
    }
    return feature;
  }

  // frames [n, F] normalised -> de-normalised, in double as numpy computes motion * std + mean.
  void Denormalize(const float* in, size_t frames, float* out) const {
    const size_t f = mean.size();
    for (size_t i = 0; i < frames; ++i) {
      for (size_t j = 0; j < f; ++j) {
        out[i * f + j] = static_cast<float>(static_cast<double>(in[i * f + j]) * std[j] + mean[j]);
      }
    }
  }
};

namespace {

// A batched denoiser from the model's pool for one NextBatch call, returned when it ends.
class DenoiserLease {
 public:
  DenoiserLease(const MotionStreamer::Impl& model, const std::vector<int64_t>& timesteps)
      : model_(model) {
    {
      std::lock_guard<std::mutex> lock(model_.pool_mutex);
      const auto it = std::find_if(model_.pool.begin(), model_.pool.end(),
                                   [&](const auto& d) { return d->timesteps() == timesteps; });
      if (it != model_.pool.end()) {
        denoiser_ = std::move(*it);
        model_.pool.erase(it);
      }
    }
    if (!denoiser_) {
      denoiser_ = std::make_unique<torch_impl::BatchHeadDenoiser>(
          model_.head, timesteps, model_.config.transformer.embed_dim);
    }
  }
  ~DenoiserLease() {
    std::lock_guard<std::mutex> lock(model_.pool_mutex);
    model_.pool.push_back(std::move(denoiser_));
  }
  DenoiserLease(const DenoiserLease&) = delete;
  DenoiserLease& operator=(const DenoiserLease&) = delete;
  torch_impl::BatchHeadDenoiser& get() { return *denoiser_; }

 private:
  const MotionStreamer::Impl& model_;
  std::unique_ptr<torch_impl::BatchHeadDenoiser> denoiser_;
};

class TorchLatentDecoder final : public LatentDecoder {
 public:
  explicit TorchLatentDecoder(const MotionStreamer::Impl& model)
      : model_(model), state_(model.tae.NewDecoderState()) {}

  FloatArray Push(const FloatArray& latents) override {
    c10::InferenceMode inference;
    if (latents.shape.size() != 2 || latents.dim(1) != model_.config.tae.latent_dim) {
      throw std::invalid_argument("streaming decoder: expected latents [n, " +
                                  std::to_string(model_.config.tae.latent_dim) + "], got " +
                                  ShapeString(latents.shape));
    }
    const at::Tensor x = torch_impl::FromArray(latents).unsqueeze(0);
    return torch_impl::ToArray(model_.tae.DecodeStep(&state_, x).squeeze(0));
  }

 private:
  const MotionStreamer::Impl& model_;
  CausalTae::DecoderState state_;
};

class TorchMotionStream final : public MotionStream {
 public:
  TorchMotionStream(const MotionStreamer::Impl& model, const StreamOptions& options,
                    std::unique_ptr<NoiseSource> noise)
      : m_(model),
        options_(options),
        noise_(noise ? std::move(noise) : std::make_unique<SeededNoise>(options.seed)),
        guided_(options.cfg_scale != 1.0f),
        cache_(model.transformer.NewCache(2)),
        workspace_(model.transformer.NewWorkspace(2 * model.config.transformer.block_size)),
        sampler_(
            MakeCosineSchedule(model.config.diffusion.train_steps,
                               options.sampling_steps > 0 ? options.sampling_steps
                                                          : model.config.diffusion.sampling_steps,
                               model.config.diffusion.clip_x0),
            options.sampler),
        denoiser_(model.head, sampler_.timesteps(), model.config.transformer.embed_dim, guided_),
        decoder_(model.tae.NewDecoderState()) {
    const int d = model.config.transformer.embed_dim;
    outputs_.resize(static_cast<size_t>(2) * model.config.transformer.block_size * d);
    last_output_.assign(2, std::vector<float>(d, 0.0f));
    latent_.resize(model.config.tae.latent_dim);
  }

  void Start(const std::string& prompt, const std::vector<float>& context) override {
    const std::vector<std::vector<float>> parts = m_.EncodeParts(prompt);
    StartWithFeature(parts.front(), context);
    QueueParts({parts.begin() + 1, parts.end()});
  }

  void StartWithFeature(const std::vector<float>& feature,
                        const std::vector<float>& context) override {
    CheckFeature(feature);
    const int latent_dim = m_.config.tae.latent_dim;
    if (context.size() % latent_dim != 0 || !AllFinite(context.data(), context.size())) {
      throw std::invalid_argument("stream: the context must be finite latents [k, " +
                                  std::to_string(latent_dim) + "], got " +
                                  std::to_string(context.size()) + " values");
    }
    c10::InferenceMode inference;
    text_ = feature;
    decoder_ = m_.tae.NewDecoderState();
    const size_t keep = std::min(context.size(), WindowCapacity() * latent_dim);
    window_.assign(context.end() - keep, context.end());
    if (!context.empty()) {  // warm the decoder's left context with the whole context
      const int64_t k = static_cast<int64_t>(context.size()) / latent_dim;
      const at::Tensor latents = at::tensor(context, at::kFloat).reshape({1, k, latent_dim});
      m_.tae.DecodeStep(&decoder_, latents);
    }
    cached_[0] = cached_[1] = 0;
    contrast_left_ = end_guard_left_ = 0;
    queued_.clear();
    started_ = true;
    failed_ = ended_ = limited_ = false;
    error_.clear();
    generated_ = prompt_latents_ = 0;
  }

  void Append(const std::string& prompt) override {
    const std::vector<std::vector<float>> parts = m_.EncodeParts(prompt);
    AppendWithFeature(parts.front());
    QueueParts({parts.begin() + 1, parts.end()});
  }

  void QueueParts(const std::vector<std::vector<float>>& features) override {
    for (const std::vector<float>& feature : features) CheckFeature(feature);
    queued_.assign(features.begin(), features.end());
  }
  size_t queued_parts() const override { return queued_.size(); }

  void AppendWithFeature(const std::vector<float>& feature) override {
    if (!started_) throw std::logic_error("stream: Append() before Start()");
    if (failed_) throw std::logic_error("stream: Append() after a failure; Start() again");
    CheckFeature(feature);
    queued_.clear();
    SwitchText(feature);
  }

  StreamStatus Next(MotionChunk* chunk) override {
    if (!started_) throw std::logic_error("stream: Next() before Start()");
    for (;;) {
      if (const std::optional<StreamStatus> done = Settled()) return *done;
      c10::InferenceMode inference;
      Condition();
      const auto start = std::chrono::steady_clock::now();
      sampler_.Sample(denoiser_, last_output_[0].data(), guided_ ? last_output_[1].data() : nullptr,
                      {options_.cfg_scale, options_.temperature}, *noise_, latent_.data(), Trace());
      timings_.head_ms = Milliseconds(start);
      if (const std::optional<StreamStatus> status = Finish(chunk)) return *status;
      // The part ended and the next began: sample its first latent.
    }
  }

  // The text becomes `feature` and the latents so far its context (Append without touching the
  // queue of parts).
  void SwitchText(const std::vector<float>& feature) {
    if (guided_ && options_.append_contrast_latents > 0) {
      previous_text_ = text_;
      contrast_left_ = options_.append_contrast_latents;
      cached_[1] = 0;  // the guidance row's text token changes too
    }
    text_ = feature;
    cached_[0] = 0;  // the text token is position 0: the conditional cache is recomputed
    const size_t context = static_cast<size_t>(m_.config.transformer.append_context_latents) *
                           m_.config.tae.latent_dim;
    if (context > 0 && window_.size() > context) {  // every position moves
      window_.erase(window_.begin(), window_.end() - context);
      cached_[1] = 0;
    }
    end_guard_left_ = options_.append_min_latents;
    ended_ = limited_ = false;
    prompt_latents_ = 0;
  }

  const std::string& error() const override { return error_; }
  int64_t latents_generated() const override { return generated_; }
  const StepTimings& last_timings() const override { return timings_; }

  // --- the parts of Next(), for MotionStreamer::NextBatch ---
  const MotionStreamer::Impl& model() const { return m_; }
  const DiffusionSampler& sampler() const { return sampler_; }
  bool started() const { return started_; }
  // The status when Next() has nothing to sample (failed, ended, at the limit), else empty.
  std::optional<StreamStatus> Settled() {
    if (failed_) return StreamStatus::kFailed;
    if (ended_) return StreamStatus::kEnded;
    const auto over = [&](int limit) { return limit > 0 && prompt_latents_ >= limit; };
    if (!queued_.empty()) {  // a part followed by another: at its time the next part begins
      if (over(options_.max_latents) || over(options_.part_max_latents)) NextPart();
      return std::nullopt;
    }
    if (limited_ || over(options_.max_latents)) {
      limited_ = true;
      return StreamStatus::kLimitReached;
    }
    return std::nullopt;
  }
  // Begins the first queued part.
  void NextPart() {
    std::vector<float> feature = std::move(queued_.front());
    queued_.erase(queued_.begin());
    SwitchText(feature);
  }
  // The transformer step: the conditions of the next latent. Under InferenceMode.
  void Condition() {
    const auto start = std::chrono::steady_clock::now();
    UpdateConditions();
    timings_.transformer_ms = Milliseconds(start);
  }
  // What the sampler needs for this stream's next latent (after Condition()).
  BatchItem SampleItem() {
    BatchItem item;
    item.cond = last_output_[0].data();
    item.uncond = guided_ ? last_output_[1].data() : nullptr;
    item.settings = {options_.cfg_scale, options_.temperature};
    item.noise = noise_.get();
    item.latent = latent_.data();
    item.trace = Trace();
    return item;
  }
  void set_head_ms(double ms) { timings_.head_ms = ms; }
  // After the latent was sampled: the end check, the decode and the bookkeeping. Empty when the
  // latent ended a part and the next part began: the caller samples again.
  std::optional<StreamStatus> Finish(MotionChunk* chunk) {
    const int latent_dim = m_.config.tae.latent_dim;
    const int d = m_.config.transformer.embed_dim;
    SamplerTrace* trace = Trace();
    if (!AllFinite(latent_.data(), latent_.size())) {
      return Fail("the sampled latent " + std::to_string(generated_) +
                  " is not finite (NaN or Inf)");
    }
    double squares = 0.0;
    for (int i = 0; i < latent_dim; ++i) {
      const float diff = latent_[i] - m_.end_latent[i];
      squares += static_cast<double>(diff) * diff;
    }
    const float distance = static_cast<float>(std::sqrt(squares));
    const auto describe = [&] {  // the chunk changes only once nothing can fail
      chunk->index = generated_;
      chunk->latent = latent_;
      chunk->conditions.resize(static_cast<size_t>(2) * d);
      std::copy(last_output_[0].begin(), last_output_[0].end(), chunk->conditions.begin());
      std::copy(last_output_[1].begin(), last_output_[1].end(), chunk->conditions.begin() + d);
      chunk->end_distance = distance;
      if (trace) chunk->trace = trace_;
    };
    // Within append_min_latents of an Append() a latent at the end latent is kept as motion: a
    // prompt that arrives mid-motion asks for more of it.
    if (options_.end_threshold > 0 && distance < options_.end_threshold && end_guard_left_ == 0) {
      if (!queued_.empty()) {
        NextPart();
        return std::nullopt;
      }
      describe();
      chunk->frames.clear();
      ended_ = true;
      return StreamStatus::kEnded;
    }

    const auto start = std::chrono::steady_clock::now();
    if (window_.size() == WindowCapacity() * latent_dim) {  // slide: every position moves
      window_.erase(window_.begin(), window_.begin() + latent_dim);
      cached_[0] = cached_[1] = 0;
    }
    window_.insert(window_.end(), latent_.begin(), latent_.end());
    const at::Tensor frames =
        m_.tae.DecodeStep(&decoder_, at::from_blob(latent_.data(), {1, 1, latent_dim}, at::kFloat));
    frames_.resize(static_cast<size_t>(frames.numel()));
    m_.Denormalize(frames.data_ptr<float>(), static_cast<size_t>(frames.size(1)), frames_.data());
    timings_.decode_ms = Milliseconds(start);
    if (!AllFinite(frames_.data(), frames_.size())) {
      return Fail("the frames decoded from latent " + std::to_string(generated_) +
                  " are not finite");
    }
    describe();
    chunk->frames = frames_;
    if (contrast_left_ > 0 && --contrast_left_ == 0) cached_[1] = 0;  // back to the empty text
    if (end_guard_left_ > 0) --end_guard_left_;
    ++generated_;
    ++prompt_latents_;
    return StreamStatus::kLatent;
  }

 private:
  SamplerTrace* Trace() { return options_.record_trace ? &trace_ : nullptr; }

  size_t WindowCapacity() const {
    return static_cast<size_t>(m_.config.transformer.ResolvedWindowLatents());
  }

  void CheckFeature(const std::vector<float>& feature) const {
    const int dim = m_.config.transformer.text_dim;
    if (static_cast<int>(feature.size()) != dim) {
      throw std::invalid_argument("stream: the text feature has " + std::to_string(feature.size()) +
                                  " values, the model expects " + std::to_string(dim));
    }
    if (!AllFinite(feature.data(), feature.size())) {
      throw std::invalid_argument("stream: the text feature holds NaN or Inf");
    }
  }

  StreamStatus Fail(const std::string& why) {
    failed_ = true;
    error_ = why;
    return StreamStatus::kFailed;
  }

  // Brings the cache rows (0: prompt; 1: the empty text, or the previous prompt while
  // contrasting) up to [text, window...] and leaves the output at the last position of each in
  // last_output_.
  void UpdateConditions() {
    const int latent_dim = m_.config.tae.latent_dim;
    const int d = m_.config.transformer.embed_dim;
    const int text_dim = m_.config.transformer.text_dim;
    const int length = 1 + static_cast<int>(window_.size() / latent_dim);
    const int rows = guided_ ? 2 : 1;
    const auto latents_from = [&](int start) {  // the latents at positions [start, length)
      return window_.data() + static_cast<size_t>(std::max(start, 1) - 1) * latent_dim;
    };
    const auto forward = [&](int row0, int count_rows, int start) {
      const int count = length - start;
      const int latents = count - (start == 0 ? 1 : 0);
      std::vector<float>& text = text_rows_;
      text.resize(static_cast<size_t>(count_rows) * text_dim);
      std::vector<float>& lat = latent_rows_;
      lat.resize(static_cast<size_t>(count_rows) * latents * latent_dim);
      for (int r = 0; r < count_rows; ++r) {
        const std::vector<float>& feature =
            row0 + r == 0 ? text_ : (contrast_left_ > 0 ? previous_text_ : m_.empty_feature);
        std::copy(feature.begin(), feature.end(), text.begin() + static_cast<size_t>(r) * text_dim);
        const float* from = latents_from(start);
        std::copy(from, from + static_cast<size_t>(latents) * latent_dim,
                  lat.begin() + static_cast<size_t>(r) * latents * latent_dim);
      }
      m_.transformer.Forward(&cache_, row0, count_rows, start, count, text.data(), lat.data(),
                             outputs_.data(), &workspace_);
      for (int r = 0; r < count_rows; ++r) {
        const float* last = outputs_.data() + (static_cast<size_t>(r) * count + count - 1) * d;
        std::copy(last, last + d, last_output_[row0 + r].begin());
        cached_[row0 + r] = length;
      }
    };
    if (rows == 2 && cached_[0] == cached_[1]) {
      if (cached_[0] < length) forward(0, 2, cached_[0]);
      return;
    }
    for (int r = 0; r < rows; ++r) {
      if (cached_[r] < length) forward(r, 1, cached_[r]);
    }
  }

  const MotionStreamer::Impl& m_;
  StreamOptions options_;
  std::unique_ptr<NoiseSource> noise_;
  bool guided_;
  torch_impl::KvCache cache_;
  torch_impl::TransformerWorkspace workspace_;
  DiffusionSampler sampler_;
  torch_impl::HeadDenoiser denoiser_;
  CausalTae::DecoderState decoder_;

  std::vector<float> text_;                 // [text_dim], the current prompt
  std::vector<float> previous_text_;        // [text_dim], the prompt before the last Append()
  std::vector<std::vector<float>> queued_;  // the parts after the current one (QueueParts)
  int contrast_left_ = 0;   // latents still guided against previous_text_ (append_contrast_latents)
  int end_guard_left_ = 0;  // latents after an Append() that cannot end yet (append_min_latents)
  std::vector<float> window_;  // [k <= block_size - 1, latent_dim], the latents in context
  int cached_[2] = {0, 0};     // positions of [text, window] held by cache rows 0 and 1
  std::vector<std::vector<float>> last_output_;  // [2][embed_dim]
  std::vector<float> outputs_, text_rows_, latent_rows_, latent_, frames_;
  bool started_ = false, failed_ = false, ended_ = false, limited_ = false;
  std::string error_;
  int64_t generated_ = 0, prompt_latents_ = 0;
  StepTimings timings_;
  SamplerTrace trace_;
};

}  // namespace

MotionStreamer::MotionStreamer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

std::vector<ExpectedTensor> MotionStreamer::ExpectedTaeWeights(const ModelConfig& config) {
  return CausalTae::ExpectedWeights(config.tae);
}

std::vector<ExpectedTensor> MotionStreamer::ExpectedTransformerWeights(const ModelConfig& config) {
  std::vector<ExpectedTensor> expected = ArTransformer::ExpectedWeights(config);
  const std::vector<ExpectedTensor> head = DiffusionHead::ExpectedWeights(config);
  expected.insert(expected.end(), head.begin(), head.end());
  return expected;
}
MotionStreamer::~MotionStreamer() = default;

std::unique_ptr<MotionStreamer> MotionStreamer::Load(
    const ModelConfig& config, const ModelFiles& files,
    std::shared_ptr<const TextEncoder> text_encoder, const LoadOptions& options) {
  config.Validate();
  if (!text_encoder) throw TextEncoderError("MotionStreamer::Load: no text encoder given");
  if (text_encoder->dim() != config.transformer.text_dim) {
    throw TextEncoderError("text encoder " + text_encoder->name() + " gives " +
                           std::to_string(text_encoder->dim()) +
                           "-value features, the model expects transformer.text_dim = " +
                           std::to_string(config.transformer.text_dim));
  }
  if (options.intra_op_threads >= 0) ApplyTorchRuntime({options.intra_op_threads});
  c10::InferenceMode inference;

  const StateDict tae_weights = ReadPart(files.tae_weights, true);
  CheckWeights(tae_weights, ExpectedTaeWeights(config), files.tae_weights);
  StateDict trans_weights = ReadPart(files.transformer_weights, false);
  CheckWeights(trans_weights, ExpectedTransformerWeights(config), files.transformer_weights);

  auto impl = std::make_unique<Impl>(config, tae_weights, &trans_weights);
  impl->mean = ReadStats(files.mean, config.tae.frame_dim, "mean");
  impl->std = ReadStats(files.std, config.tae.frame_dim, "standard deviation");
  if (!files.end_latent.empty()) {
    const NpyArray end = ReadNpy(files.end_latent);
    if (end.element_count() != config.tae.latent_dim) {
      throw NpyError(files.end_latent + ": the end latent has " +
                     std::to_string(end.element_count()) + " values, the model's latents have " +
                     std::to_string(config.tae.latent_dim));
    }
    impl->end_latent = end.ToFloats();
  } else {  // the encoding of one latent's worth of zero (mean-pose) frames
    at::Tensor mu, logvar;
    impl->tae.Encode(at::zeros({1, config.tae.frames_per_latent(), config.tae.frame_dim}), &mu,
                     &logvar);
    impl->end_latent = torch_impl::ToArray(mu.reshape({-1})).values;
  }
  impl->text_encoder = std::move(text_encoder);
  try {
    impl->empty_feature = impl->EncodeText("");
  } catch (const TextEncoderError& e) {
    throw TextEncoderError(std::string("the empty prompt '' (the unconditional branch of "
                                       "classifier-free guidance) cannot be encoded: ") +
                           e.what());
  }
  return std::unique_ptr<MotionStreamer>(new MotionStreamer(std::move(impl)));
}

std::unique_ptr<MotionStreamer> MotionStreamer::Load(const ModelBundle& bundle,
                                                     const LoadOptions& options) {
  return Load(bundle.config, bundle.files, MakeTextEncoder(bundle.text_encoder), options);
}

const ModelConfig& MotionStreamer::config() const { return impl_->config; }

StreamOptions MotionStreamer::DefaultStreamOptions() const {
  StreamOptions options;
  const SamplingConfig& s = impl_->config.sampling;
  options.cfg_scale = s.cfg_scale;
  options.temperature = s.temperature;
  options.end_threshold = s.end_threshold;
  options.max_latents = s.max_latents;
  options.append_contrast_latents = s.append_contrast_latents;
  options.append_min_latents = s.append_min_latents;
  options.sampler = impl_->config.diffusion.sampler;
  options.sampling_steps = impl_->config.diffusion.sampling_steps;
  return options;
}

std::unique_ptr<MotionStream> MotionStreamer::NewStream(const StreamOptions& options,
                                                        std::unique_ptr<NoiseSource> noise) const {
  if (!(options.temperature >= 0) || !std::isfinite(options.cfg_scale) || options.max_latents < 0 ||
      options.append_contrast_latents < 0 || options.append_min_latents < 0 ||
      options.part_max_latents < 0) {
    throw std::invalid_argument(
        "stream options: need temperature >= 0, a finite cfg_scale, max_latents >= 0, "
        "append_contrast_latents >= 0, append_min_latents >= 0 and part_max_latents >= 0");
  }
  const int train_steps = impl_->config.diffusion.train_steps;
  if (options.sampling_steps < 0 || options.sampling_steps > train_steps) {
    throw std::invalid_argument("stream options: sampling_steps " +
                                std::to_string(options.sampling_steps) + " is outside [1, " +
                                std::to_string(train_steps) +
                                "] (the model's diffusion.train_steps; 0: the model's default)");
  }
  c10::InferenceMode inference;
  return std::make_unique<TorchMotionStream>(*impl_, options, std::move(noise));
}

void MotionStreamer::NextBatch(const std::vector<MotionStream*>& streams,
                               const std::vector<MotionChunk*>& chunks,
                               std::vector<StreamStatus>* statuses) const {
  CheckBatch(streams, chunks);
  std::vector<TorchMotionStream*> batch(streams.size());
  for (size_t i = 0; i < streams.size(); ++i) {
    batch[i] = dynamic_cast<TorchMotionStream*>(streams[i]);
    if (!batch[i] || &batch[i]->model() != impl_.get()) {
      throw std::invalid_argument("NextBatch: stream " + std::to_string(i) +
                                  " was not made by this generator");
    }
    if (!batch[i]->started()) {
      throw std::logic_error("NextBatch: stream " + std::to_string(i) + " was never started");
    }
  }
  statuses->assign(streams.size(), StreamStatus::kFailed);
  std::vector<size_t> sampling;  // the streams that sample a latent
  for (size_t i = 0; i < batch.size(); ++i) {
    if (const std::optional<StreamStatus> done = batch[i]->Settled()) {
      (*statuses)[i] = *done;
    } else {
      sampling.push_back(i);
    }
  }
  if (sampling.size() <= 1) {  // nothing to batch: exactly Next()
    for (size_t i : sampling) (*statuses)[i] = batch[i]->Next(chunks[i]);
    return;
  }
  c10::InferenceMode inference;
  for (size_t i : sampling) batch[i]->Condition();  // each stream's own KV cache
  // One denoising loop per sampler (method and steps) among the streams, in order of first use.
  std::vector<bool> done(batch.size(), false);
  for (size_t first : sampling) {
    if (done[first]) continue;
    const DiffusionSampler& sampler = batch[first]->sampler();
    std::vector<size_t> group;
    std::vector<BatchItem> items;
    for (size_t i : sampling) {
      const DiffusionSampler& other = batch[i]->sampler();
      if (done[i] || other.method() != sampler.method() ||
          other.timesteps() != sampler.timesteps()) {
        continue;
      }
      done[i] = true;
      group.push_back(i);
      items.push_back(batch[i]->SampleItem());
    }
    DenoiserLease denoiser(*impl_, sampler.timesteps());
    const auto start = std::chrono::steady_clock::now();
    sampler.SampleBatch(denoiser.get(), items);
    const double head_ms = Milliseconds(start);
    for (size_t i : group) batch[i]->set_head_ms(head_ms);
  }
  for (size_t i : sampling) {
    if (const std::optional<StreamStatus> status = batch[i]->Finish(chunks[i])) {
      (*statuses)[i] = *status;
    } else {  // a part ended and the next began: its first latent, on its own
      (*statuses)[i] = batch[i]->Next(chunks[i]);
    }
  }
}

void MotionStreamer::ReleaseCaches() const {
  std::vector<std::unique_ptr<torch_impl::BatchHeadDenoiser>> released;
  {
    std::lock_guard<std::mutex> lock(impl_->pool_mutex);
    released.swap(impl_->pool);
  }
}  // (freed here, outside the lock)

MotionStreamer::Encoding MotionStreamer::Encode(const FloatArray& frames) const {
  c10::InferenceMode inference;
  if (frames.shape.size() != 2) {
    throw std::invalid_argument("Encode: expected frames [T, frame_dim], got " +
                                ShapeString(frames.shape));
  }
  at::Tensor mu, logvar;
  impl_->tae.Encode(torch_impl::FromArray(frames).unsqueeze(0), &mu, &logvar);
  return {torch_impl::ToArray(mu.squeeze(0)), torch_impl::ToArray(logvar.squeeze(0))};
}

FloatArray MotionStreamer::Decode(const FloatArray& latents) const {
  return NewLatentDecoder()->Push(latents);
}

std::unique_ptr<LatentDecoder> MotionStreamer::NewLatentDecoder() const {
  c10::InferenceMode inference;
  return std::make_unique<TorchLatentDecoder>(*impl_);
}

FloatArray MotionStreamer::TransformerForward(const FloatArray& text,
                                              const FloatArray& latents) const {
  c10::InferenceMode inference;
  const ModelConfig& c = impl_->config;
  if (text.shape.size() != 2 || text.dim(1) != c.transformer.text_dim) {
    throw std::invalid_argument("TransformerForward: expected text [B, " +
                                std::to_string(c.transformer.text_dim) + "], got " +
                                ShapeString(text.shape));
  }
  const int64_t batch = text.dim(0);
  const int64_t k = latents.shape.size() == 3 ? latents.dim(1) : -1;
  RequireShape(latents, {batch, k, c.tae.latent_dim}, "TransformerForward latents");
  const int count = static_cast<int>(k + 1);
  torch_impl::KvCache cache = impl_->transformer.NewCache(static_cast<int>(batch));
  torch_impl::TransformerWorkspace ws =
      impl_->transformer.NewWorkspace(static_cast<int>(batch) * count);
  std::vector<float> out(static_cast<size_t>(batch) * count * c.transformer.embed_dim);
  impl_->transformer.Forward(&cache, 0, static_cast<int>(batch), 0, count, text.values.data(),
                             latents.values.data(), out.data(), &ws);
  return FloatArray({batch, count, c.transformer.embed_dim}, std::move(out));
}

FloatArray MotionStreamer::HeadForward(const FloatArray& x, const std::vector<int64_t>& t,
                                       const FloatArray& c) const {
  c10::InferenceMode inference;
  const DiffusionHead& head = impl_->head;
  const int64_t n = static_cast<int64_t>(t.size());
  RequireShape(x, {n, head.latent_dim()}, "HeadForward x");
  RequireShape(c, {n, impl_->config.transformer.embed_dim}, "HeadForward c");
  torch_impl::HeadWorkspace ws = head.NewWorkspace(static_cast<int>(n));
  at::Tensor mods = at::zeros({n, head.modulation_width()});
  head.Modulations(t.data(), c.values.data(), &mods, &ws);
  std::vector<float> eps(static_cast<size_t>(n) * head.latent_dim());
  head.Predict(x.values.data(), mods.data_ptr<float>(), eps.data(), &ws);
  return FloatArray({n, head.latent_dim()}, std::move(eps));
}

FloatArray MotionStreamer::HeadForwardWithCfg(const FloatArray& x, const std::vector<int64_t>& t,
                                              const FloatArray& c, float cfg_scale) const {
  const int64_t n = static_cast<int64_t>(t.size());
  const int64_t latent = impl_->config.tae.latent_dim;
  if (n % 2 != 0)
    throw std::invalid_argument("HeadForwardWithCfg: needs an even batch, got " +
                                std::to_string(n));
  RequireShape(x, {n, latent}, "HeadForwardWithCfg x");
  FloatArray combined = x;  // x[:N/2] twice
  std::copy(x.values.begin(), x.values.begin() + n / 2 * latent,
            combined.values.begin() + n / 2 * latent);
  FloatArray eps = HeadForward(combined, t, c);
  const size_t half = static_cast<size_t>(n / 2 * latent);
  for (size_t i = 0; i < half; ++i) {
    const float cond = eps.values[i], uncond = eps.values[half + i];
    const float difference = cond - uncond;
    eps.values[i] = eps.values[half + i] = uncond + cfg_scale * difference;
  }
  return eps;
}

FloatArray MotionStreamer::TimestepFrequencies(const std::vector<int64_t>& t) const {
  c10::InferenceMode inference;
  return torch_impl::ToArray(impl_->head.TimestepFrequencies(at::tensor(t, at::kLong)));
}

FloatArray MotionStreamer::RopeTable() const {
  return torch_impl::ToArray(impl_->transformer.rope());
}

const std::vector<float>& MotionStreamer::end_latent() const { return impl_->end_latent; }
const std::vector<float>& MotionStreamer::empty_text_feature() const {
  return impl_->empty_feature;
}
const TextEncoder& MotionStreamer::text_encoder() const { return *impl_->text_encoder; }

FloatArray MotionStreamer::Normalize(const FloatArray& frames) const {
  const int64_t f = impl_->config.tae.frame_dim;
  if (frames.shape.size() != 2 || frames.dim(1) != f) {
    throw std::invalid_argument("Normalize: expected frames [T, " + std::to_string(f) + "]");
  }
  FloatArray out = frames;
  for (size_t i = 0; i < out.values.size(); ++i) {
    const size_t j = i % f;
    out.values[i] = static_cast<float>((frames.values[i] - impl_->mean[j]) / impl_->std[j]);
  }
  return out;
}

FloatArray MotionStreamer::Denormalize(const FloatArray& frames) const {
  const int64_t f = impl_->config.tae.frame_dim;
  if (frames.shape.size() != 2 || frames.dim(1) != f) {
    throw std::invalid_argument("Denormalize: expected frames [T, " + std::to_string(f) + "]");
  }
  FloatArray out = frames;
  impl_->Denormalize(frames.values.data(), static_cast<size_t>(frames.dim(0)), out.values.data());
  return out;
}

}  // namespace kinema::model
