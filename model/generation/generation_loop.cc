// The generation thread: picks up to max_batch streams with the least buffered motion, applies
// their queued prompt changes, samples one latent for each in one batched model step and decodes
// them into SmplFrames, outside the mutex. It times every round (the real-time capacity) and,
// when no stream is left, gives the memory back. Also the start-up calibration of round costs.
#include "model/generation/generation_loop.h"

#include <algorithm>
#include <chrono>
#include <exception>
#include <string>
#include <vector>

#include "model/motion/smpl_frame_conversion.h"
#include "msgs/runtime/free_memory.h"

namespace kinema::model {
namespace {

// Whether the generation thread may work on the stream: not taken, not ending.
bool Servable(const StreamSlot& slot) {
  return !slot.busy && !slot.retired && !slot.generation_done && !slot.stop_requested &&
         (slot.stream || !slot.changes.empty());
}

// Whether the stream needs its next latent: a prompt change, or room in its buffer.
bool NeedsWork(const StreamSlot& slot, const GenerationSettings& settings) {
  return Servable(slot) &&
         (!slot.changes.empty() || static_cast<int>(slot.buffer.size()) < settings.buffer_frames);
}

// Up to max_batch streams for the next round: those that need work, the fewest buffered frames
// first (ties: the least recently served, then the smaller id); then, to fill the batch, those
// that will need a latent within the next latent's frames. That keeps streams started apart in
// the same rounds, which the batched model step serves at less than the cost of one round each
// (the real-time capacity counts on it). None when no stream needs work.
std::vector<std::shared_ptr<StreamSlot>> PickStreams(GenerationService::State& state,
                                                     const GenerationSettings& settings) {
  const int frames_per_latent = state.generator.config().tae.frames_per_latent();
  std::vector<std::shared_ptr<StreamSlot>> needy, joining;
  for (auto& [id, slot] : state.streams) {
    if (NeedsWork(*slot, settings)) {
      needy.push_back(slot);
    } else if (Servable(*slot) &&
               static_cast<int>(slot->buffer.size()) < settings.buffer_frames + frames_per_latent) {
      joining.push_back(slot);
    }
  }
  if (needy.empty()) return needy;
  const auto first = [](const std::shared_ptr<StreamSlot>& a,
                        const std::shared_ptr<StreamSlot>& b) {
    if (a->buffer.size() != b->buffer.size()) return a->buffer.size() < b->buffer.size();
    if (a->last_served != b->last_served) return a->last_served < b->last_served;
    return a->id < b->id;
  };
  const auto take = [&](std::vector<std::shared_ptr<StreamSlot>>& from, size_t n) {
    n = std::min(n, from.size());
    std::partial_sort(from.begin(), from.begin() + n, from.end(), first);
    from.resize(n);
  };
  const size_t max_batch = static_cast<size_t>(settings.max_batch);
  take(needy, max_batch);
  take(joining, max_batch - needy.size());
  needy.insert(needy.end(), joining.begin(), joining.end());
  return needy;
}

// What one round of work on a stream produced.
struct RoundResult {
  std::vector<msgs::SmplFrame> frames;
  bool prompt_over = false;  // the current prompt's motion ended (end latent or its limit)
  std::string error;         // the stream failed
};

void ApplyChange(const GenerationService::State& state, StreamSlot& slot, PromptChange& change) {
  if (change.starts_stream) {
    slot.stream = state.generator.NewStream(slot.options);
    slot.stream->StartWithFeature(change.feature);
    slot.stream->QueueParts(change.later_parts);
    slot.decoder.Reset();
    slot.segment = 0;
    slot.next_frame = 0;
  } else {
    slot.stream->AppendWithFeature(change.feature);
    slot.stream->QueueParts(change.later_parts);
    ++slot.segment;
  }
  slot.segment_latents = 0;
  slot.latent_limit = change.latent_limit;
  slot.idle = change.idle;
}

// The frames of the latent in slot.chunk, and the prompt's latent count.
void Decode(const GenerationService::State& state, const GenerationSettings& settings,
            StreamSlot& slot, RoundResult* result) {
  const int frame_dim = state.generator.config().tae.frame_dim;
  const int64_t n = static_cast<int64_t>(slot.chunk.frames.size()) / frame_dim;
  FeatureMatrix features(n, frame_dim);
  for (int64_t i = 0; i < n * frame_dim; ++i) features.data()[i] = slot.chunk.frames[i];
  slot.decoder.DecodeChunk(features, &slot.poses);
  for (SmplPose& pose : slot.poses) {
    // The frames carry the neutral skeleton: it stands where the model's body stood at frame 0.
    if (slot.next_frame == 0) slot.lift = NeutralSkeletonLift(pose);
    pose.root_position.y() += slot.lift;
    msgs::SmplFrame frame;
    frame.stream = slot.id;
    frame.frame = slot.next_frame++;
    frame.segment = slot.segment;
    frame.fps = static_cast<float>(settings.fps);
    PoseToSmplFrame(pose, &frame);
    result->frames.push_back(std::move(frame));
  }
  ++slot.segment_latents;
  if (slot.latent_limit > 0 && slot.segment_latents >= slot.latent_limit) {
    result->prompt_over = true;
  }
}

// One latent for each slot, sampled together (MotionGenerator::NextBatch). Runs outside the
// mutex: only [gen] fields of the slots are touched. A codec error (a decoded value out of
// range) or a prompt change that cannot be applied fails that stream only; an unexpected error
// of the batched model step fails every stream of the batch (none can be trusted to go on).
std::vector<RoundResult> GenerateBatch(const GenerationService::State& state,
                                       const GenerationSettings& settings,
                                       const std::vector<std::shared_ptr<StreamSlot>>& slots,
                                       std::vector<std::deque<PromptChange>>& changes) {
  std::vector<RoundResult> results(slots.size());
  std::vector<size_t> ready;  // the slots in the batch
  std::vector<MotionStream*> streams;
  std::vector<MotionChunk*> chunks;
  for (size_t i = 0; i < slots.size(); ++i) {
    try {
      for (PromptChange& change : changes[i]) ApplyChange(state, *slots[i], change);
      ready.push_back(i);
      streams.push_back(slots[i]->stream.get());
      chunks.push_back(&slots[i]->chunk);
    } catch (const std::exception& e) {
      results[i].error = e.what();
    }
  }
  std::vector<StreamStatus> statuses;
  try {
    state.generator.NextBatch(streams, chunks, &statuses);
  } catch (const std::exception& e) {
    for (size_t i : ready) results[i].error = e.what();
    return results;
  }
  for (size_t k = 0; k < ready.size(); ++k) {
    StreamSlot& slot = *slots[ready[k]];
    RoundResult& result = results[ready[k]];
    if (statuses[k] == StreamStatus::kFailed) {
      result.error = slot.stream->error();
    } else if (statuses[k] != StreamStatus::kLatent) {
      result.prompt_over = true;
    } else {
      try {
        Decode(state, settings, slot, &result);
      } catch (const std::exception& e) {
        result.error = e.what();
      }
    }
  }
  return results;
}

// Gives the memory the streams held back to the system: the model's caches (sized for the
// largest batch so far), then the free pages of the heap. glibc keeps what a thread freed in
// that thread's arena, so the tensors and buffers of ended streams (allocated by the generation
// thread, freed by whichever thread dropped the stream) would otherwise stay resident.
void ReleaseFreeMemory(const MotionGenerator& generator) {
  generator.ReleaseCaches();
  msgs::ReturnFreeMemory();
}

double MillisecondsSince(std::chrono::steady_clock::time_point begin) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - begin)
      .count();
}

}  // namespace

void RunGenerationLoop(GenerationService::State& state, const GenerationSettings& settings) {
  std::unique_lock<std::mutex> lock(state.mutex);
  bool release_due = true;  // the calibration's streams, then each time the last stream ends
  while (true) {
    std::vector<std::shared_ptr<StreamSlot>> slots;
    state.work.wait(lock, [&] {
      if (state.shutdown) return true;
      slots = PickStreams(state, settings);
      return !slots.empty() || (release_due && state.streams.empty() && state.replaced.empty());
    });
    if (state.shutdown) return;
    if (slots.empty()) {  // no stream left (their slots are gone): their memory goes back
      release_due = false;
      lock.unlock();
      ReleaseFreeMemory(state.generator);
      lock.lock();
      continue;
    }
    release_due = true;

    std::vector<std::deque<PromptChange>> changes(slots.size());
    for (size_t i = 0; i < slots.size(); ++i) {
      slots[i]->busy = true;
      slots[i]->last_served = ++state.rounds;
      changes[i].swap(slots[i]->changes);
    }
    lock.unlock();
    const auto begin = std::chrono::steady_clock::now();
    std::vector<RoundResult> results = GenerateBatch(state, settings, slots, changes);
    const double round_ms = MillisecondsSince(begin);
    lock.lock();
    // A round that starts a stream also makes it (its caches, the prompt's first positions): a
    // one-off, not what serving the streams costs from then on.
    const bool starts = std::any_of(changes.begin(), changes.end(), [](const auto& queued) {
      return std::any_of(queued.begin(), queued.end(),
                         [](const PromptChange& c) { return c.starts_stream; });
    });
    if (settings.pacing == Pacing::kRealTime && !starts) {
      state.costs.Record(static_cast<int>(slots.size()), round_ms);
    }

    for (size_t i = 0; i < slots.size(); ++i) {
      StreamSlot& slot = *slots[i];
      RoundResult& result = results[i];
      slot.busy = false;
      if (slot.retired) {  // replaced while generating: its frames go nowhere
        state.counters.frames_discarded += result.frames.size();
        continue;
      }
      if (!result.frames.empty()) ++state.counters.latents;
      const auto ready = std::chrono::steady_clock::now();
      for (msgs::SmplFrame& frame : result.frames) slot.buffer.push_back({std::move(frame), ready});
      if (!result.error.empty()) {
        slot.generation_done = true;
        slot.end_reason = "failed: " + result.error;
        ++state.counters.streams_failed;
        state.errors["generation"] = "stream '" + slot.id + "' ended: " + result.error;
      } else if (result.prompt_over && slot.changes.empty()) {
        // An idle prompt whose motion ended at once would end again at once, round after
        // round, without a frame: the stream ends instead.
        if (settings.on_motion_end == OnMotionEnd::kIdle &&
            !(slot.idle && slot.segment_latents == 0)) {
          slot.changes.push_back({false, state.idle_feature, {}, 0, /*idle=*/true});
        } else {
          slot.generation_done = true;
        }
      }
    }
    state.generated.notify_all();
  }
}

void WaitForCushion(const GenerationService::State& state, const GenerationSettings& settings,
                    std::chrono::milliseconds max_wait) {
  const size_t cushion = static_cast<size_t>(std::max(1, 2 * settings.buffer_frames / 3));
  const double latent_ms = state.generator.config().tae.frames_per_latent() / settings.fps * 1000;
  std::unique_lock<std::mutex> lock(state.mutex);
  int generating = 0;
  for (const auto& [id, slot] : state.streams) generating += !slot->generation_done;
  // Streams that are not served in real time anyway would never build the cushion: waiting
  // would only hold the prompt up.
  if (generating == 0 || !state.costs.calibrated() ||
      state.costs.PeriodMs(generating) > latent_ms) {
    return;
  }
  state.generated.wait_for(lock, max_wait, [&] {
    if (state.shutdown) return true;
    for (const auto& [id, slot] : state.streams) {
      if (!slot->generation_done && !slot->retired && slot->buffer.size() < cushion) return false;
    }
    return true;
  });
}

void CalibrateRoundCosts(GenerationService::State& state, const GenerationSettings& settings,
                         int rounds) {
  const int largest = std::min(settings.max_batch, settings.max_streams);
  std::vector<int> sizes;
  for (int n = 1; n < largest; n *= 2) sizes.push_back(n);
  sizes.push_back(largest);
  StreamOptions options = state.generator.DefaultStreamOptions();
  options.end_threshold = 0;  // the motion must not end mid-measurement
  options.max_latents = 0;
  const std::vector<float> feature(state.generator.config().transformer.text_dim, 0.0f);
  std::vector<std::shared_ptr<StreamSlot>> slots;
  std::vector<std::deque<PromptChange>> starts(largest);
  for (int i = 0; i < largest; ++i) {
    slots.push_back(std::make_shared<StreamSlot>(DecoderConfig{NeutralSkeleton(), false}));
    slots.back()->id = "calibration " + std::to_string(i);
    slots.back()->options = options;
    slots.back()->options.seed = i + 1;
    starts[i].push_back({true, feature, {}, 0, false});
  }
  GenerateBatch(state, settings, slots, starts);  // untimed: the streams start, buffers grow
  // Largest first: the smaller sizes reuse what the larger ones allocated. (Costs need not grow
  // with the size: a batched round may cost less than one of a single stream, which takes
  // another code path; every size is timed.)
  for (auto n = sizes.rbegin(); n != sizes.rend(); ++n) {
    const std::vector<std::shared_ptr<StreamSlot>> batch(slots.begin(), slots.begin() + *n);
    std::vector<std::deque<PromptChange>> none(batch.size());
    std::vector<double> ms;
    for (int r = 0; r < std::max(rounds, 1); ++r) {
      const auto begin = std::chrono::steady_clock::now();
      GenerateBatch(state, settings, batch, none);
      ms.push_back(MillisecondsSince(begin));
    }
    std::nth_element(ms.begin(), ms.begin() + ms.size() / 2, ms.end());
    state.costs.SetCalibrated(*n, std::max(ms[ms.size() / 2], 1e-3), static_cast<int>(ms.size()));
  }
}

}  // namespace kinema::model
