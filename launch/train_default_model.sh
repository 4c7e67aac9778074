#!/usr/bin/env bash
# Re-trains the project's default MotionStreamer from scratch on this machine (75 min to two hours
# on 2 idle cores; measured on 2026-12-14: data sets 15 s, TAE 13 min, latents 1 min, AR 45 min,
# decoder 13 min on 1 thread, evaluation 2 min): two data sets -> TAE -> latents -> AR -> the TAE
# tuned on the TAE's data set and the first 60 % of the real clips in ../shared/data, played at five
# speeds (the encoder anchored to the latents the AR stage learnt and to the end latent, with terms
# on the joint positions and the root's path integrated over 128-frame windows; skipped without the
# clips) -> the text encoder's WordNet synonym lexicon (seconds) -> evaluation report (the real
# clips' TAE error on their last 40 %, the procedural clips' on the TAE draw's test split, as in the
# shipped model's report).
# Two draws of the procedural data set, as the shipped model in assets/models/default/ was trained:
# the TAE learns the default draw (clips up to 10 s); the AR stage learns the TAE's latents of a
# second draw, normalised with the first's statistics, whose clips last at most 8 s, so that a
# motion's sampled length stays well inside the model's 77-latent block, and 30 % of whose
# two-segment clips are locomotion followed by a turn, a spin, a wave or standing, half of the turns
# and spins beginning mid-stride. The AR stage sees each caption's clip whole (76-latent windows).
# With the TAE trained on the second draw instead (measured on 2026-12-13, AR --end-weight 3, 3600
# iterations), prompt following fell from 79 to 73 % (turns 84 -> 52 %, their heading changes spread
# wider) while stop rose from 89 to 94 %. With this script's TAE but 60 % follow-ups, half of them
# turns (`--follow-locomotion 0.6 --follow-families
# turn_in_place,turn_in_place,turn_in_place,spin,wave,stand_idle`) and END_WEIGHT=3, stop rose to
# 99 % but spins fell to 11 % (they stopped after 137 deg, median), prompt following to 70 %, and
# the walk-then-turn streams stayed at 1 in 10 (measured 2026-12-13). Checked against the shipped
# model on 2026-12-12: this script's two draws were byte-identical to those it was trained on, its
# TAE equal to the shipped one's before tuning once rounded to float16, its latents of the AR draw
# byte-identical and the AR stage's first iterations logged the same losses. A whole run on
# 2026-12-14 (74 min on 2 cores) still draws the same data (the same statistics), and a stage run
# twice gives the same bits, but its TAE no longer equals the shipped one (weights differ by up to
# 0.28). Not because of the code: the code of 2026-12-12 (efc2b62) trains the same bits here as
# today's (40 TAE iterations compared). So most likely because of the machine: LibTorch's and
# OpenBLAS's kernels sum in an order that depends on the CPU: the shipped TAE was trained on
# 2026-12-12, when the project's benchmarks ran on an AMD EPYC, and this run on an Intel Xeon. Its
# model scored, seed 1 (seed 2): real clips 37.2 / 38.7 mm, prompt following 79.8 % (78.8 %), turns
# 53.6 % (55.4 %), spins 71 % (63 %), stop 97.6 % (96.6 %), continuation 4 of 10, 10.3 ms per
# latent; the shipped model 35.2 / 36.5 mm, 83.7 % (81.4 %), turns 62.5 % (67 %), spins 82 % (68 %),
# stop 95.7 % (97.3 %), 7 of 10. The shipped TAE tuning (2026-12-14) is this script's decoder stage,
# run on that TAE and the shipped AR weights: its five speeds, encoder anchor and root weight took
# the real clips' held-out error from 49.3 / 48.4 mm (encoder frozen, real clips as recorded) to
# 41.6 / 47.6 mm, and the position and path terms over 128-frame windows (2026-12-14) to
# 35.2 / 36.5 mm, with prompt following and stop kept (model/README.md, Training). The decoder stage
# runs on 1 thread, as the shipped tuning did (a run is bit-identical only at the same thread
# count). The AR stage runs 4500 iterations (measured 2026-12-13 with the model config's sampling:
# with 3000, as the model before this one, turns ran on into spins: the turn-left-90 probe passed
# 43 % instead of 58 %). 6500 gave no more (measured 2026-12-14 on the 2026-12-14 run's TAE, latents
# and decoder stage, AR 65 min): prompt following 79.3 % (4500: 79.8 %), turns 58.0 % (53.6), walks
# 67 % (74), spins 66 % (71), stop 97.4 % (97.6). Less sampling noise lifts that re-train a little:
# temperature 0.9 gave 81.1 % (seed 2: 80.6 %), turns 60.7 % (57.1 %), stop 96.5 % (96.2 %); 0.85,
# seed 1, 81.4 %, turns 64.3 %, stop 95.0 %. The AR stage's seed alone moves it further: the same
# run's AR stage with --seed 2 gave 76.4 %, turns 42 %, spins 56 %, stop 97.3 %, continuation 7 of
# 10 (seed 1: 79.8 %, 53.6 %, 71 %, 97.6 %, 4 of 10). The shipped model keeps 0.95: with 0.9 its
# stop rate fell to 94.4 % (assets/configs/kinema_default.yaml). Drawing turns 2.5 and spins 2
# times as often for the AR draw (kinema_dataset generate --family-weight
# turn_in_place=2.5,spin=2, 12000 clips; same TAE, 2026-12-14) lifted turns to 65.2 % but
# dropped squats to 52 % (prompt following 73.4 %): not used. With the evaluation's 20 turn
# captions (16 before; 2026-12-14) the re-train scores 81.0 % (seed 2: 82.5 %), turns 58 %
# (61 %), stop 97.8 % (97.8 %); the shipped model 82.2 % (82.0 %), turns 64 % (71 %), stop
# 95.5 % (95.8 %). A transformer of 6 layers instead of 4 (same TAE, data and seed; AR ~1 h)
# did worse: 77.5 %, turns 53 %, spins 48 % (4 layers: 68 %), stop 97.2 %.
# The TAE trains on its data set alone. With a fifth of its windows from the real clips
# (kinema_train tae --real-clip) the real clips' held-out error stayed at 52 / 60 mm after the
# decoder tuning, while its heading reconstruction and the AR stage's turns got worse.
#
# Usage: launch/train_default_model.sh [WORK_DIR]     (default: /tmp/kinema_train_default)
# Every stage resumes from its checkpoint when re-run with the same WORK_DIR, so an interrupted
# run continues where it stopped. Environment: THREADS (default 2), SEED (default 1),
# TAE_ITERATIONS, AR_ITERATIONS, END_WEIGHT (kinema_train ar --end-weight), DECODER_ITERATIONS,
# CLIPS (each draw's size) override the defaults below.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
work="${1:-/tmp/kinema_train_default}"
threads="${THREADS:-2}"
seed="${SEED:-1}"
clips="${CLIPS:-10000}"
tae_iterations="${TAE_ITERATIONS:-3000}"
ar_iterations="${AR_ITERATIONS:-4500}"
end_weight="${END_WEIGHT:-1}"
decoder_iterations="${DECODER_ITERATIONS:-1500}"
real_train_fraction=0.6
# OpenMP workers sleep instead of spinning at barriers: on a shared 2-core machine spinning
# made training 5x slower whenever anything else ran (measured: 0.3 vs 1.5 TAE it/s).
export OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-PASSIVE}"
config="$root/assets/configs/kinema_default.yaml"
bin="$root/build/nodes"
say() { printf '[train] %s\n' "$*" >&2; }

[ -x "$bin/kinema_train" ] || "$root/launch/setup.sh" >&2
mkdir -p "$work"
if [ ! -f "$work/tae_dataset/dataset.json" ]; then
  say "TAE data set: $clips clips"
  "$bin/kinema_dataset" generate "$work/tae_dataset" --count "$clips" --seed "$seed" \
    --threads "$threads"
fi
if [ ! -f "$work/dataset/dataset.json" ]; then
  say "AR data set: $clips clips of at most 8 s with follow-ups"
  "$bin/kinema_dataset" generate "$work/dataset" --count "$clips" --seed "$seed" --max-seconds 8 \
    --follow-locomotion 0.3 --follow-families turn_in_place,spin,wave,stand_idle \
    --follow-moving 0.5 --threads "$threads"
  # Every later stage normalises with the TAE's statistics, which the model ships with.
  cp "$work/tae_dataset/mean.npy" "$work/tae_dataset/std.npy" "$work/dataset/"
fi
common=(--config "$config" --work "$work" --threads "$threads" --seed "$seed")
say "TAE: $tae_iterations iterations"
"$bin/kinema_train" tae --dataset "$work/tae_dataset" "${common[@]}" --iterations "$tae_iterations" \
  --batch 64 --window 64 --lr 3e-4 --warmup 500 --checkpoint-every 500
say "latents"
"$bin/kinema_train" latents --dataset "$work/dataset" "${common[@]}"
say "AR: $ar_iterations iterations"
"$bin/kinema_train" ar --dataset "$work/dataset" "${common[@]}" --iterations "$ar_iterations" \
  --batch 40 --max-latents 76 --head-repeat 2 --lr 2e-4 --checkpoint-every 250 --later-share 0.4 \
  --context-share 0.8 --end-weight "$end_weight"
real_clips=()
for clip in "$root"/../shared/data/*_272.npy; do [ -f "$clip" ] && real_clips+=(--real-clip "$clip"); done
if [ ${#real_clips[@]} -gt 0 ]; then
  say "decoder: $decoder_iterations iterations on the TAE's data set and the first" \
    "${real_train_fraction} of the real clips"
  "$bin/kinema_train" decoder --dataset "$work/tae_dataset" --config "$config" --work "$work" \
    --threads 1 --seed "$seed" --iterations "$decoder_iterations" --lr 2e-4 --real-share 0.3 \
    --real-speeds 0.8,0.9,1,1.12,1.25 --encoder-anchor 100 --root-weight 14 \
    --position-weight 20 --path-weight 4 --window 128 --batch 32 \
    --real-train-fraction "$real_train_fraction" "${real_clips[@]}"
else
  say "decoder: no real clips in ../shared/data; the decoder stays as the TAE trained it"
  real_train_fraction=0
fi
say "text encoder: WordNet synonym lexicon of the training captions"
"$bin/kinema_dataset" lexicon "$work/dataset" --encoder "$work/model/text_encoder.json"
say "evaluation"
"$bin/kinema_evaluate" --model "$work/model/model.yaml" --dataset "$work/tae_dataset" \
  --out "$work/evaluation" --threads "$threads" --seed "$seed" "${real_clips[@]}" \
  --real-clip-from "$real_train_fraction" >/dev/null
say "the trained model: $work/model/model.yaml; its evaluation: $work/evaluation/evaluation.md"
say "to ship it: rm -rf '$root/assets/models/default' && cp -r '$work/model' '$root/assets/models/default'"
