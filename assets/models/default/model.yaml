# The default model: trained by launch/train_default_model.sh (kinema_train, model/training/ar_training.h).
# Its TAE was trained on the procedural data set (kinema_dataset generate --count 10000 --seed 1).
# Its AR model was trained (4500 iterations) on that TAE's latents of another draw: clips of at
# most 8 s (--max-seconds 8, so that a motion's sampled length stays well inside the 77-latent
# block) and follow-ups (--follow-locomotion 0.3 --follow-families
# turn_in_place,spin,wave,stand_idle --follow-moving 0.5: 30 % of the two-segment clips are
# locomotion, then a turn, a spin, a wave or standing, and half of the turns and spins begin
# mid-stride). Its text encoder carries the WordNet synonym lexicon of the training captions
# (kinema_dataset lexicon), and the motion ends at a distance of 0.5 from the end latent. It
# samples with the whole 50-step DDPM schedule, guidance 3, an x0 bound of 20 and 0.95 of the
# per-step noise (assets/configs/kinema_default.yaml says why). Its TAE was tuned (kinema_train
# decoder --encoder-anchor 100: the encoder held to the latents the AR stage learnt and to the
# end latent) on the data set and the first 60 % of the real clips in ../shared/data, played at
# five speeds. Its streams attend to the 76 latents it was trained on (window_latents: whole
# clips); an appended prompt keeps 1 latent of context and its first 4 latents are guided
# against the prompt before (append_contrast_latents) and cannot end the motion before 12
# latents (append_min_latents; assets/configs/kinema_default.yaml says why for both).
# Evaluation: evaluation.md and evaluation.json beside this file (the figures: docs/results.md).
format: kinema-model-config
version: 1
name: kinema-default
tae:
  frame_dim: 272
  width: 256
  down_t: 2
  stride_t: 2
  depth: 3
  dilation_growth_rate: 3
  latent_dim: 16
  logvar_clamp: [-30, 20]
transformer:
  block_size: 78
  layers: 4
  heads: 4
  embed_dim: 256
  text_dim: 768
  mlp_hidden: 0
  rope_base: 10000
  norm_eps: 9.99999975e-06
  window_latents: 76
  append_context_latents: 1
head:
  width: 384
  blocks: 3
  frequency_dim: 256
diffusion:
  train_steps: 50
  sampling_steps: 50
  sampler: ddpm
  schedule: cosine
  clip_x0: 20
precision:
  transformer: float32
  head: float32
  head_modulation: float32
sampling:
  cfg_scale: 3
  temperature: 0.95
  end_threshold: 0.5
  max_latents: 0
  append_contrast_latents: 4
  append_min_latents: 12
files:
  tae_weights: model.safetensors
  transformer_weights: model.safetensors
  mean: mean.npy
  std: std.npy
  end_latent: end_latent.npy
text_encoder:
  kind: hashing
  path: text_encoder.json
