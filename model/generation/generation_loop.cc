// The generation thread: picks up to max_batch streams with the least buffered motion, applies
// their queued prompt changes, samples one latent for each in one batched model step and decodes
// them into SmplFrames, outside the mutex.
#include "model/generation/generation_loop.h"

#include <algorithm>
#include <chrono>
#include <exception>
#include <string>
#include <vector>

#include "model/motion/smpl_frame_conversion.h"

namespace kinema::model {
namespace {

bool Eligible(const StreamSlot& slot, const GenerationSettings& settings) {
  if (slot.busy || slot.retired || slot.generation_done || slot.stop_requested) return false;
  return !slot.changes.empty() ||
         (slot.stream && static_cast<int>(slot.buffer.size()) < settings.buffer_frames);
}

// Up to max_batch eligible streams, those with the fewest buffered frames first; ties go to
// the least recently served, then to the smaller id.
std::vector<std::shared_ptr<StreamSlot>> PickStreams(GenerationService::State& state,
                                                     const GenerationSettings& settings) {
  std::vector<std::shared_ptr<StreamSlot>> eligible;
  for (auto& [id, slot] : state.streams) {
    if (Eligible(*slot, settings)) eligible.push_back(slot);
  }
  const auto first = [](const std::shared_ptr<StreamSlot>& a,
                        const std::shared_ptr<StreamSlot>& b) {
    if (a->buffer.size() != b->buffer.size()) return a->buffer.size() < b->buffer.size();
    if (a->last_served != b->last_served) return a->last_served < b->last_served;
    return a->id < b->id;
  };
  const size_t n = std::min(eligible.size(), static_cast<size_t>(settings.max_batch));
  std::partial_sort(eligible.begin(), eligible.begin() + n, eligible.end(), first);
  eligible.resize(n);
  return eligible;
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
    slot.decoder.Reset();
    slot.segment = 0;
    slot.next_frame = 0;
  } else {
    slot.stream->AppendWithFeature(change.feature);
    ++slot.segment;
  }
  slot.segment_latents = 0;
  slot.latent_limit = change.latent_limit;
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

}  // namespace

void RunGenerationLoop(GenerationService::State& state, const GenerationSettings& settings) {
  std::unique_lock<std::mutex> lock(state.mutex);
  while (true) {
    std::vector<std::shared_ptr<StreamSlot>> slots;
    state.work.wait(lock, [&] {
      if (state.shutdown) return true;
      slots = PickStreams(state, settings);
      return !slots.empty();
    });
    if (state.shutdown) return;

    std::vector<std::deque<PromptChange>> changes(slots.size());
    for (size_t i = 0; i < slots.size(); ++i) {
      slots[i]->busy = true;
      slots[i]->last_served = ++state.rounds;
      changes[i].swap(slots[i]->changes);
    }
    lock.unlock();
    std::vector<RoundResult> results = GenerateBatch(state, settings, slots, changes);
    lock.lock();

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
        ++state.counters.streams_failed;
        state.errors["generation"] = "stream '" + slot.id + "' ended: " + result.error;
      } else if (result.prompt_over && slot.changes.empty()) {
        if (settings.on_motion_end == OnMotionEnd::kIdle) {
          slot.changes.push_back({false, state.idle_feature, 0});
        } else {
          slot.generation_done = true;
        }
      }
    }
  }
}

}  // namespace kinema::model
