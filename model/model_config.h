// The sizes and defaults of a MotionStreamer model, and where its files are.
//
// Every size the implementation uses comes from a ModelConfig: nothing about sizes is
// hard-coded. A config ships with each set of weights as a YAML file (format in
// model/README.md; the published sizes are assets/configs/motionstreamer_published.yaml).
// Whether the config matches the weights is checked when the weights are loaded: every
// expected key and shape is derived from these numbers.
#pragma once

#include <stdexcept>
#include <string>

#include "model/kernels/packed_linear.h"
#include "model/sampling/sampling_method.h"
#include "msgs/runtime/config.h"

namespace kinema::model {

// Causal temporal autoencoder (Causal_HumanTAE).
struct TaeConfig {
  int frame_dim = 272;           // features per motion frame
  int width = 1024;              // conv channels (the published hidden_size == width)
  int down_t = 2;                // stride-2 stages; frames per latent = 2^down_t
  int stride_t = 2;              // temporal stride of a stage; only 2 is supported
  int depth = 3;                 // residual blocks per stage
  int dilation_growth_rate = 3;  // block dilations are rate^(depth-1) ... rate^0, in that order
  int latent_dim = 16;           // channels of one latent
  float logvar_min = -30.0f;     // encoder log-variance clamp, lower bound
  float logvar_max = 20.0f;      // encoder log-variance clamp, upper bound

  int frames_per_latent() const { return 1 << down_t; }
};

// Causal LLaMA-style transformer (LLaMAHF without its diffusion head).
struct TransformerConfig {
  int block_size = 78;       // positions: 1 text token + up to block_size - 1 latents
  int layers = 12;           // blocks
  int heads = 12;            // attention heads; embed_dim must be a multiple
  int embed_dim = 768;       // model width D
  int text_dim = 768;        // text feature size (sentence-T5-XXL: 768)
  int mlp_hidden = 0;        // SwiGLU hidden size; 0 = the published rule from embed_dim
  double rope_base = 10000;  // RoPE frequency base
  float norm_eps = 1e-5f;    // RMSNorm epsilon
  // Latents a stream's transformer attends to: the sequence length the model was trained on
  // (kinema_train ar --max-latents). Past it the window slides, so that no position is one the
  // model never saw. 0 = block_size - 1 (the published model, trained on whole motions).
  int window_latents = 0;
  // Latents of motion kept as context when a prompt is appended: as many as the trainer's
  // context windows held (max_latents / 2), so the new caption starts where it was trained to.
  // 0 = the whole window.
  int append_context_latents = 0;

  int head_size() const { return embed_dim / heads; }
  int ResolvedWindowLatents() const { return window_latents > 0 ? window_latents : block_size - 1; }
  // mlp_hidden, or int(8 * D / 3) rounded up to a multiple of 256 (2048 for D = 768).
  int ResolvedMlpHidden() const;
};

// The diffusion head (SimpleMLPAdaLN).
struct HeadConfig {
  int width = 1792;         // residual MLP width
  int blocks = 9;           // AdaLN residual blocks
  int frequency_dim = 256;  // sinusoidal timestep embedding size (cos half first)
};

// DDPM noise schedule and sampler.
struct DiffusionConfig {
  int train_steps = 50;     // diffusion steps the head was trained with
  int sampling_steps = 50;  // steps used to sample (respaced evenly if fewer)
  // The default sampler of a stream (a stream may choose another, with its own steps).
  SamplingMethod sampler = SamplingMethod::kDdpm;
  std::string schedule = "cosine";  // beta schedule; only "cosine" is supported
  // Bound on |x0|, the clean latent each step predicts, before the posterior mean (guided
  // diffusion's clip_denoised, with a bound in latent units); 0: none, as the published sampler.
  // Near t = T the cosine schedule multiplies the noise prediction's error by ~1000 in x0, so a
  // briefly trained head needs it to stay on the latent distribution.
  float clip_x0 = 0.0f;
};

// Defaults of a stream (each stream may override them).
struct SamplingConfig {
  float cfg_scale = 4.0f;      // classifier-free guidance scale (1 = no guidance)
  float temperature = 1.0f;    // scales the per-step DDPM noise (not the initial noise)
  float end_threshold = 0.1f;  // L2 distance to the end latent that ends a motion; <= 0: never
  int max_latents = 0;         // latents per prompt before the stream stops; 0 = no limit
  // For this many latents after an appended prompt, guidance contrasts the new prompt with the
  // one before instead of with the empty text: it steers away from the motion that was asked
  // before, which the context latents carry on. 0: the published guidance throughout.
  int append_contrast_latents = 0;
  // Latents after an appended prompt before the end latent may end the motion: a prompt that
  // arrives mid-motion asks for more motion, and a stream that ends a latent or two later did
  // not follow it. A latent that reaches the end latent before then is kept as motion (it
  // decodes to a standing pose). 0: the end latent ends the motion at once, as always.
  int append_min_latents = 0;
};

// How the linear layers' weights are held at inference (model/kernels/packed_linear.h):
// float32 is exact; bfloat16 and int8 read half and a quarter of the bytes per call, which is
// what bounds the time of a call at the batch sizes of sampling. Activations, accumulation,
// norms, the TAE and the sampler arithmetic stay float32 whatever is chosen here.
struct PrecisionConfig {
  kernels::WeightPrecision transformer = kernels::WeightPrecision::kFloat32;  // all its linears
  // The head's per-step layers (input projection, the blocks' MLPs, the final linear): read at
  // every denoising step.
  kernels::WeightPrecision head = kernels::WeightPrecision::kFloat32;
  // The head's condition embedding and adaLN modulation layers: once per latent, on every
  // step's rows at once.
  kernels::WeightPrecision head_modulation = kernels::WeightPrecision::kFloat32;
};

struct ModelConfig {
  std::string name;  // free text, for logs
  TaeConfig tae;
  TransformerConfig transformer;
  HeadConfig head;
  DiffusionConfig diffusion;
  SamplingConfig sampling;
  PrecisionConfig precision;

  // Throws msgs::ConfigError for any non-positive size, a width not divisible by the heads, an odd
  // head size (RoPE rotates pairs), an unsupported schedule or stride, and the like.
  void Validate() const;
};

// The files of one model. Paths are absolute or relative to the working directory once
// loaded (LoadModelBundle resolves them against the config file's folder).
struct ModelFiles {
  std::string tae_weights;          // torch.save {'net': ...} or safetensors (keys tae.*)
  std::string transformer_weights;  // torch.save {'trans': ...} or safetensors
  std::string mean;                 // .npy [frame_dim]: normalisation mean
  std::string std;                  // .npy [frame_dim]: normalisation standard deviation
  std::string end_latent;           // .npy [1, latent_dim] or [latent_dim]; empty: the TAE's
                                    // encoding (mu) of frames_per_latent zero frames
};

// How prompts become text features (see model/text/text_encoder.h).
struct TextEncoderConfig {
  // "table": precomputed embeddings; "hashing": the project's own; "sentence-t5": a
  // sentence-transformers folder (the published model's sentence-t5-xxl).
  std::string kind = "table";
  std::string path;        // the table file (format in model/README.md), the hashing encoder's
                           // parameter file, or the sentence-t5 folder
  std::string cache = {};  // sentence-t5: a table whose prompts are answered from it (optional)
  int threads = 0;         // sentence-t5: threads encoding a prompt; 0 = all cores
};

// A config file: the model config plus its files and text encoder.
struct ModelBundle {
  ModelConfig config;
  ModelFiles files;
  TextEncoderConfig text_encoder;
};

// Parses the YAML text of a config file. Unknown keys are errors (they are usually typos).
// `source` names the text in messages. Throws msgs::ConfigError.
ModelBundle ParseModelBundle(const std::string& yaml_text, const std::string& source);

// Reads and parses a config file and resolves relative paths in it against its folder.
// Throws msgs::ConfigError.
ModelBundle LoadModelBundle(const std::string& path);

}  // namespace kinema::model
