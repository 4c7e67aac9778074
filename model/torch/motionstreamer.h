// MotionStreamer in LibTorch: loading a model and running it, whole or by component.
//
// MotionStreamer is the MotionGenerator the generation node uses (see
// model/motion_generator.h for streams). It also exposes each component on plain arrays, for
// tests and tools: the TAE encoder and decoder (whole-sequence and streaming), the
// transformer (a full, uncached forward), the diffusion head, the timestep embedding and the
// RoPE table. Shapes are stated per call; batch 1 unless a batch dimension is shown.
//
// Loading reads the published torch.save checkpoints directly (no Python) or safetensors
// files, checks every expected key and shape against the config (a WeightsError lists all
// missing, unexpected and mis-shaped keys), and reads the normalisation statistics and the
// end latent. Threads: LoadOptions::intra_op_threads is applied to the process-wide LibTorch
// pool. All inference runs under torch::InferenceMode (no autograd).
//
// A MotionStreamer is immutable once loaded: every method is const and thread-safe.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "model/checkpoint/state_dict.h"
#include "model/float_array.h"
#include "model/model_config.h"
#include "model/motion_generator.h"
#include "model/text/text_encoder.h"

namespace kinema::model {

struct LoadOptions {
  int intra_op_threads = 0;  // LibTorch intra-op threads (process-wide); 0 = all cores,
                             // -1 = leave the current setting
};

// Decodes latents into frames as they come, keeping the decoder's causal left context: the
// frames equal those of decoding the whole sequence at once. One per stream, one thread.
class LatentDecoder {
 public:
  virtual ~LatentDecoder() = default;
  // latents [n, latent_dim] -> normalised frames [n * frames_per_latent, frame_dim].
  // Throws std::invalid_argument for a wrong shape.
  virtual FloatArray Push(const FloatArray& latents) = 0;
};

class MotionStreamer final : public MotionGenerator {
 public:
  // Loads the model `config` describes from `files`, with `text_encoder` for prompts (it must
  // encode the empty prompt: the unconditional branch). Throws msgs::ConfigError (bad config),
  // WeightsError (unreadable weights, or weights that do not match the config), NpyError
  // (statistics, end latent), TextEncoderError (the encoder's size differs from
  // config.transformer.text_dim, or it cannot encode '').
  static std::unique_ptr<MotionStreamer> Load(const ModelConfig& config, const ModelFiles& files,
                                              std::shared_ptr<const TextEncoder> text_encoder,
                                              const LoadOptions& options = {});
  // As above with the files and text encoder a config file names (LoadModelBundle).
  static std::unique_ptr<MotionStreamer> Load(const ModelBundle& bundle,
                                              const LoadOptions& options = {});
  ~MotionStreamer() override;

  // Every key and shape the weights for `config` hold: the TAE's (the 'net' entry, tae.*) and
  // the AR model's (the 'trans' entry: transformer.*, out_proj.*, diff_loss.net.*).
  static std::vector<ExpectedTensor> ExpectedTaeWeights(const ModelConfig& config);
  static std::vector<ExpectedTensor> ExpectedTransformerWeights(const ModelConfig& config);

  // --- MotionGenerator ---
  const ModelConfig& config() const override;
  StreamOptions DefaultStreamOptions() const override;
  std::unique_ptr<MotionStream> NewStream(
      const StreamOptions& options, std::unique_ptr<NoiseSource> noise = nullptr) const override;
  // Runs each sampling stream's transformer step on its own KV cache, then the denoising loop
  // once for all the streams with the same sampler (method and steps): every step one
  // diffusion-head forward on the rows of all of them (2 per guided stream, 1 per stream with
  // cfg_scale 1), then each stream's end check, decode and bookkeeping as Next() does them. A
  // batch with a single sampling stream is Next().
  void NextBatch(const std::vector<MotionStream*>& streams, const std::vector<MotionChunk*>& chunks,
                 std::vector<StreamStatus>* statuses) const override;
  // Frees the pooled batched denoisers (those in use by a NextBatch stay theirs).
  void ReleaseCaches() const override;

  // --- components ---
  struct Encoding {
    FloatArray mu;      // [T / frames_per_latent (floor), latent_dim]
    FloatArray logvar;  // same shape, clamped to the config's range
  };
  // Normalised frames [T, frame_dim], T >= frames_per_latent.
  Encoding Encode(const FloatArray& frames) const;
  // latents [n, latent_dim] -> normalised frames [n * frames_per_latent, frame_dim].
  FloatArray Decode(const FloatArray& latents) const;
  std::unique_ptr<LatentDecoder> NewLatentDecoder() const;
  // The uncached transformer: text [B, text_dim] and latents [B, k, latent_dim] (k >= 0,
  // k + 1 <= block_size) -> outputs after ln_f and out_proj [B, k + 1, embed_dim]; the output
  // at position i conditions latent i + 1.
  FloatArray TransformerForward(const FloatArray& text, const FloatArray& latents) const;
  // The diffusion head: x [N, latent_dim], model timesteps t [N], conditions c [N, embed_dim]
  // -> predicted noise [N, latent_dim].
  FloatArray HeadForward(const FloatArray& x, const std::vector<int64_t>& t,
                         const FloatArray& c) const;
  // The reference's forward_with_cfg: rows [0, N/2) of c are conditional, [N/2, N) the empty
  // text; only x[:N/2] is used (duplicated); both halves of the result hold
  // eps_u + cfg_scale (eps_c - eps_u). N must be even.
  FloatArray HeadForwardWithCfg(const FloatArray& x, const std::vector<int64_t>& t,
                                const FloatArray& c, float cfg_scale) const;
  // The sinusoidal timestep embedding [N, frequency_dim] of t [N].
  FloatArray TimestepFrequencies(const std::vector<int64_t>& t) const;
  // The RoPE table [block_size, head_size / 2, 2] (cos, sin).
  FloatArray RopeTable() const;

  const std::vector<float>& end_latent() const;          // [latent_dim]
  const std::vector<float>& empty_text_feature() const;  // [text_dim], encoded once
  const TextEncoder& text_encoder() const;
  // frames [T, frame_dim]: normalised <-> 272-dim features, (x - mean) / std and back.
  FloatArray Normalize(const FloatArray& frames) const;
  FloatArray Denormalize(const FloatArray& frames) const;

  struct Impl;

 private:
  explicit MotionStreamer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace kinema::model
