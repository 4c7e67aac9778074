# The project's own default MotionStreamer: sizes chosen so that training it from scratch
# (launch/train_default_model.sh) takes a couple of hours on a 2-core CPU and generation runs well
# over 10x faster than real time there (a latent is 4 frames = 133 ms); measured figures:
# docs/results.md. Parameters: TAE 5.1 M, AR 6.6 M; shipped with float16 matrices, ~23 MB. No
# files section: this is the sizes file kinema_train reads; the trained model folder gets its own
# model.yaml with its files. Format: model/README.md.
format: kinema-model-config
version: 1
name: kinema-default

tae:
  frame_dim: 272
  width: 256                # conv channels
  down_t: 2                 # 4 frames per latent
  stride_t: 2
  depth: 3
  dilation_growth_rate: 3
  latent_dim: 16
  logvar_clamp: [-30, 20]

transformer:
  block_size: 78            # 1 text token + 77 latents (clips up to 10 s = 75 latents + end)
  layers: 4
  heads: 4
  embed_dim: 256
  text_dim: 768             # the hashing text encoder's 768 values
  rope_base: 10000
  norm_eps: 1.0e-5
  append_context_latents: 1 # latents of context an appended prompt keeps. With more, a stream
                            # follows the motion so far and hardly the new text (the text is
                            # one position against the context's many); the switch stays smooth
                            # either way, since the decoder keeps the whole motion. The quick
                            # pivots that follow need the retargeter to keep the legs apart and
                            # the sampling noise below (temperature) to stay balanced.

head:
  width: 384
  blocks: 3
  frequency_dim: 256

diffusion:
  train_steps: 50
  sampling_steps: 50        # the whole schedule: with fewer respaced steps more turns ran on
                            # past their angle; 50 steps still run well faster than real time
  schedule: cosine
  clip_x0: 20               # |x0| bound per step, about the largest training latent value:
                            # keeps a stray step's x0 on the latent distribution (near t = T the
                            # cosine schedule magnifies the noise prediction's error). A much
                            # lower bound cuts the latents of fast rotation: spins then run at a
                            # turn's speed and rarely end

sampling:
  cfg_scale: 3.0             # stronger guidance drives turns on into spins
  temperature: 0.95          # scales DDPM's per-step noise: less noise follows the text more
                             # and ends motions less often; 0.95 keeps both targets
  end_threshold: 0.5         # distance to the end latent that ends a motion. No training latent
                             # comes that close; a smaller threshold ends too few motions, a
                             # larger one cuts spins short
  max_latents: 0
  append_contrast_latents: 4 # after an appended prompt, 4 latents guided against the prompt
                             # before instead of the empty text: steers away from the motion the
                             # kept context carries on (more walk-then-turn streams turn)
  append_min_latents: 12     # an appended prompt plays for at least 12 latents (1.6 s) before
                             # the end latent may end it: the model sometimes samples the end a
                             # latent or two after the switch (a walk that stops instead of
                             # turning)

text_encoder:
  kind: hashing             # model/text/hashing_text_encoder.h; no path: the built-in parameters
