# The project's own default MotionStreamer: sizes chosen so that TAE + AR training takes under
# 2 hours on a 2-core CPU (launch/train_default_model.sh: TAE ~0.45 s/step x 3000, AR ~1 s/step
# x 4500) and generation runs over 10x faster than real time (a latent is 4 frames = 133 ms).
# Parameters: TAE 5.1 M, AR 6.6 M; shipped with float16 matrices, ~23 MB. No files section: this is the sizes file kinema_train
# reads; the trained model folder gets its own model.yaml with its files. Format:
# model/README.md.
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
                            # follows the motion so far and hardly the new text: walk, then "a
                            # person turns left" turned >= 45 deg left in 6 of 40 streams with 38
                            # (half the training window, the default), 13/40 with 2, 25/40 with 1
                            # (2026-12-14, temperature 1; 19/40 with 0.95); the switch stays
                            # smooth (the decoder keeps the whole motion). It waited for the
                            # retargeter to keep the legs apart in the quick pivots that
                            # follow, and for temperature 0.95 (the demo with
                            # 1.0 left the ZMP outside the feet on 20.5-20.9 % of frames; with
                            # 0.95 on 5.6-7.7 %, 8 of 8 runs passing)

head:
  width: 384
  blocks: 3
  frequency_dim: 256

diffusion:
  train_steps: 50
  sampling_steps: 50        # the whole schedule: with 25 respaced steps more turns ran on past
                            # their angle (turn-left-90 probe 51 % vs 58 %); 50 steps still run
                            # 13x faster than real time on 2 cores
  schedule: cosine
  clip_x0: 20               # |x0| bound per step, about the largest training latent value (|z|
                            # up to ~20): keeps a stray step's x0 on the latent distribution. A
                            # bound of 5 (the earlier default) cut the latents of fast rotation:
                            # spins ran at a turn's speed (~150 deg/s, not 300-500), rarely ended

sampling:
  cfg_scale: 3.0             # 4 drove turns on into spins once the x0 bound no longer capped them
  temperature: 0.95          # scales DDPM's per-step noise. Evaluation (2026-12-14), seeds 1 / 2:
                             # 1.0 gave prompt following 80.8 / 80.9 %, turn left 90 58.0 / 67.0 %,
                             # stop 96.8 / 98.1 %; 0.95: 83.7 / 80.6, 62.5 / 64.3, 95.7 / 97.3;
                             # 0.9: 83.8, 67.0, 94.4 (seed 1); 0.8: 84.5, 69.6, 90.7 (seed 1):
                             # less noise follows the text more and ends less often
  end_threshold: 0.5         # distance to the end latent that ends a motion. No training latent
                             # comes closer than 1.38; on the default model 0.1 ended 27 % of the
                             # evaluation's generations, 0.5 about 55 %, with the same prompt
                             # following (1.0: 63 %, spins cut short)
  max_latents: 0
  append_contrast_latents: 4 # after an appended prompt, 4 latents guided against the prompt
                             # before instead of the empty text. "A person walks forward" then
                             # "a person turns left", 40 streams (2026-12-14): turns of >= 45 deg
                             # after the switch 19 -> 26 (2 latents: 23, 8: 24, 16: 24); a jump
                             # after the walk 4 -> 5 of 20, a right-hand wave 5 -> 9 of 20
  append_min_latents: 12     # an appended prompt plays for at least 12 latents (1.6 s) before
                             # the end latent may end it. Same 40 streams (2026-12-14, the TAE
                             # before the position term): >= 45 deg after the switch 25 -> 28
                             # (8: 27, 16: 28, 24: 28 but turns ran on to 150-230 deg); of the
                             # evaluation's ten, 5 -> 7, three of the misses having ended 2-13
                             # latents after the switch

text_encoder:
  kind: hashing             # model/text/hashing_text_encoder.h; no path: the built-in parameters
