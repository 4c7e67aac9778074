// The parts of the evaluation (model/evaluation/evaluation.h) that the quality guard
// (model/evaluation/quality_guard.h) reuses: generating a motion from prompts, decoding it to
// poses, the held-out captions of a probed family, the per-latent speed, running jobs on worker
// threads, progress lines and the numbers of the Markdown reports. Internal to
// model/evaluation/.
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "model/evaluation/evaluation.h"
#include "model/motion/features.h"
#include "model/motion/smpl_body.h"
#include "model/torch/motionstreamer.h"
#include "model/torch/torch_runtime.h"

namespace kinema::model::evaluation_parts {

struct Generation {
  std::vector<float> frames;  // de-normalised, [T * frame_dim]
  int64_t latents = 0;
  bool ended = false;
  int switch_frame = -1;              // first frame of the appended prompt's motion
  std::vector<float> latents_values;  // the emitted latents, [latents * latent_dim]
};

// Generates `prompts` in one stream: each prompt until the end latent or `max_latents`, later
// prompts appended. One LibTorch thread: the caller parallelises across streams. Throws
// std::runtime_error when the stream fails.
Generation Generate(const MotionStreamer& model, const std::vector<std::string>& prompts,
                    uint64_t seed, int max_latents);

// The latents a generation may run for: `max_latents` (0: no cut), at most the block size - 1.
int GenerationLatents(const MotionStreamer& model, int max_latents);

// De-normalised frames [T * frame_dim] -> poses (empty for no frames).
FeatureMatrix ToFeatures(const std::vector<float>& values, int64_t frame_dim);
std::vector<SmplPose> Poses(const std::vector<float>& frames, int64_t frame_dim);

// Up to `count` distinct captions no training caption uses, for a probed family, with their
// phrasing tier ("unseen words" or "unseen sentence"); see the definition.
std::vector<std::pair<std::string, std::string>> HeldOutCaptions(const ProbedFamily& probed,
                                                                 int count, uint64_t seed);

// Milliseconds per latent of one stream at `threads` LibTorch threads, over `latents` latents.
SpeedResult MeasureSpeed(const MotionStreamer& model, int threads, int latents);

// Passes `line` to `progress`, if there is one.
inline void Say(const EvaluationProgress& progress, const std::string& line) {
  if (progress) progress(line);
}

// `value` with `decimals` digits after the point, as the Markdown reports print numbers.
std::string Fixed(double value, int decimals);

// Runs job(i) for i in [0, count) on `threads` workers of one LibTorch thread each; reports
// progress every ~10 %.
template <typename Job>
void RunParallel(int64_t count, int threads, const std::string& what,
                 const EvaluationProgress& progress, const Job& job) {
  std::atomic<int64_t> next{0}, done{0};
  std::mutex error_mutex;
  std::string error;
  const auto start = std::chrono::steady_clock::now();
  const auto worker = [&] {
    // OpenMP keeps the thread count per thread: each worker runs its streams on one thread.
    ApplyTorchRuntime({1});
    while (true) {
      const int64_t i = next.fetch_add(1);
      if (i >= count) return;
      try {
        job(i);
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (error.empty()) error = e.what();
      }
      const int64_t finished = done.fetch_add(1) + 1;
      if (progress && (finished % std::max<int64_t>(1, count / 10) == 0 || finished == count)) {
        const double seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        progress(what + ": " + std::to_string(finished) + "/" + std::to_string(count) + "  " +
                 std::to_string(static_cast<int>(seconds)) + " s");
      }
    }
  };
  std::vector<std::thread> workers;
  for (int t = 0; t < threads; ++t) workers.emplace_back(worker);
  for (std::thread& t : workers) t.join();
  if (!error.empty()) throw std::runtime_error(what + ": " + error);
}

}  // namespace kinema::model::evaluation_parts
