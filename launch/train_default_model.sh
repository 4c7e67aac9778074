#!/usr/bin/env bash
# Re-trains the project's default MotionStreamer from scratch on this machine (a couple of hours
# on 2 idle cores): two data sets -> TAE -> latents -> AR -> the TAE tuned on the TAE's data set
# and the first 60 % of the real clips in ../shared/data, played at five speeds (the encoder
# anchored to the latents the AR stage learnt and to the end latent, with terms on the joint
# positions and the root's path integrated over 128-frame windows; skipped without the clips) ->
# the text encoder's WordNet synonym lexicon and its prompt reader -> the evaluation report (the
# real clips' TAE error on their last 40 %, the procedural clips' on the TAE draw's test split,
# as in the shipped model's report; the held-out prompts and the README demo).
# Two draws of the procedural data set: the TAE learns the default draw (clips up to 10 s); the
# AR stage learns the TAE's latents of a second draw, normalised with the first's statistics,
# whose clips last at most 8 s (a motion's sampled length stays well inside the model's 77-latent
# block) and 30 % of whose two-segment clips are locomotion followed by a turn, a spin, a wave or
# standing, half of the turns and spins beginning mid-stride, so that the model learns what an
# appended prompt does. The AR stage sees each caption's clip whole (76-latent windows). The
# decoder stage runs on 1 thread, as the shipped tuning did: a run is bit-identical only at the
# same thread count and on the same kind of CPU. What each stage and option does:
# model/README.md ("kinema_train"); the shipped model's figures: docs/results.md.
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
# workers make training several times slower whenever anything else runs.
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
"$bin/kinema_dataset" lexicon "$work/dataset" --encoder "$work/model/text_encoder.json" \
  --read-prompts
say "evaluation"
"$bin/kinema_evaluate" --model "$work/model/model.yaml" --dataset "$work/tae_dataset" \
  --out "$work/evaluation" --threads "$threads" --seed "$seed" "${real_clips[@]}" \
  --real-clip-from "$real_train_fraction" --heldout "$root/model/evaluation/heldout/prompts.tsv" \
  >/dev/null
say "the trained model: $work/model/model.yaml; its evaluation: $work/evaluation/evaluation.md"
say "to ship it: rm -rf '$root/assets/models/default' && cp -r '$work/model' '$root/assets/models/default'" \
  "&& cp '$work'/evaluation/*.json '$work'/evaluation/*.md '$root/assets/models/default/'" \
  "&& python3 '$root/bench/write_results.py'"
