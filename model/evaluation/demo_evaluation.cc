#include "model/evaluation/demo_evaluation.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "model/evaluation/motion_measures.h"
#include "model/evaluation/parts.h"
#include "model/evaluation/probes.h"
#include "model/evaluation/prompt_probes.h"

namespace kinema::model {
namespace {

using evaluation_parts::Fixed;
using evaluation_parts::Poses;
using evaluation_parts::RunParallel;

constexpr double kFps = 30.0;
constexpr double kPromptSeconds = 5.0;  // launch/run.sh's --max-duration default

// Mean joint speed of each frame against the one before, m/s (frame 0: 0).
std::vector<double> MeanJointSpeeds(const std::vector<SmplPose>& poses) {
  std::vector<double> speeds(poses.size(), 0.0);
  for (size_t f = 1; f < poses.size(); ++f) {
    double sum = 0.0;
    for (int j = 0; j < kJointCount; ++j) {
      sum += (poses[f].positions[j] - poses[f - 1].positions[j]).norm() * kFps;
    }
    speeds[f] = sum / kJointCount;
  }
  return speeds;
}

// Seconds from `switch_frame` to the first frame whose speed or heading rate leaves the range of
// the second before it (see the header), or -1.
double ResponseSeconds(const std::vector<SmplPose>& poses, int switch_frame) {
  const int window = static_cast<int>(kFps);
  if (switch_frame < window + 1 || switch_frame >= static_cast<int>(poses.size())) return -1.0;
  const std::vector<double> speed = MeanJointSpeeds(poses);
  const std::vector<double> yaw = UnwrappedYaw(poses);
  std::vector<double> rate(poses.size(), 0.0);
  for (size_t f = 1; f < poses.size(); ++f) rate[f] = (yaw[f] - yaw[f - 1]) * kFps * 180.0 / M_PI;
  const auto range = [&](const std::vector<double>& v, double floor, double* lo, double* hi) {
    const auto [min, max] =
        std::minmax_element(v.begin() + switch_frame - window, v.begin() + switch_frame);
    const double margin = 0.25 * (*max - *min) + floor;
    *lo = *min - margin;
    *hi = *max + margin;
  };
  double speed_lo, speed_hi, rate_lo, rate_hi;
  range(speed, 0.05, &speed_lo, &speed_hi);
  range(rate, 5.0, &rate_lo, &rate_hi);
  for (size_t f = switch_frame; f < poses.size(); ++f) {
    if (speed[f] < speed_lo || speed[f] > speed_hi || rate[f] < rate_lo || rate[f] > rate_hi) {
      return (static_cast<double>(f) - switch_frame) / kFps;
    }
  }
  return -1.0;
}

DemoTrial RunDemoTrial(const MotionStreamer& model, uint64_t seed) {
  StreamOptions options = model.DefaultStreamOptions();
  options.seed = seed;
  options.max_latents = 0;  // each prompt is counted here, over all of its parts, as the node does
  std::unique_ptr<MotionStream> stream = model.NewStream(options);
  const int frame_dim = model.config().tae.frame_dim;
  const int limit = static_cast<int>(
      std::ceil(kPromptSeconds * kFps / model.config().tae.frames_per_latent() - 1e-4));
  std::vector<float> frames;
  MotionChunk chunk;
  int switch_frame = 0;
  DemoTrial trial;
  trial.seed = seed;
  for (int prompt = 0; prompt < 2; ++prompt) {
    if (prompt == 0) {
      stream->Start(kDemoFirstPrompt);
    } else {
      switch_frame = static_cast<int>(frames.size()) / frame_dim;
      stream->Append(kDemoAppendedPrompt);
    }
    for (int latents = 0; latents < limit; ++latents) {
      const StreamStatus status = stream->Next(&chunk);
      if (status == StreamStatus::kFailed) throw std::runtime_error(stream->error());
      if (status != StreamStatus::kLatent) break;
      frames.insert(frames.end(), chunk.frames.begin(), chunk.frames.end());
      if (prompt == 1) ++trial.appended_latents;
    }
  }
  const std::vector<SmplPose> poses = Poses(frames, frame_dim);
  const std::vector<SmplPose> walk(poses.begin(), poses.begin() + switch_frame);
  const std::vector<SmplPose> after(poses.begin() + switch_frame, poses.end());
  trial.walk_advance_m = walk.empty() ? 0.0 : MeasureMotion(walk, kFps).advance;
  trial.turn_deg = after.empty() ? 0.0 : MeasureMotion(after, kFps).heading_change;
  trial.waved_right =
      ProbePromptPart({"wave_right", {}}, after, kFps, PartRole::kUpperBody).success;
  trial.response_s = ResponseSeconds(poses, switch_frame);
  return trial;
}

int Count(const std::vector<DemoTrial>& trials, bool (DemoTrial::*test)() const) {
  return static_cast<int>(
      std::count_if(trials.begin(), trials.end(), [&](const DemoTrial& t) { return (t.*test)(); }));
}

// The median answer time of the trials that answered, or -1 when none did.
double MedianResponse(const std::vector<DemoTrial>& trials) {
  std::vector<double> times;
  for (const DemoTrial& t : trials) {
    if (t.response_s >= 0) times.push_back(t.response_s);
  }
  return times.empty() ? -1.0 : Percentile(std::move(times), 0.5);
}

}  // namespace

std::vector<DemoTrial> EvaluateDemo(const MotionStreamer& model, int seeds, uint64_t seed,
                                    int threads, const EvaluationProgress& progress) {
  std::vector<DemoTrial> trials(static_cast<size_t>(std::max(0, seeds)));
  RunParallel(static_cast<int64_t>(trials.size()), threads, "README demo", progress,
              [&](int64_t i) { trials[i] = RunDemoTrial(model, seed + static_cast<uint64_t>(i)); });
  return trials;
}

std::string DemoReportJson(const std::vector<DemoTrial>& trials) {
  nlohmann::json json;
  json["prompts"] = {kDemoFirstPrompt, kDemoAppendedPrompt};
  json["trials"] = trials.size();
  json["success"] = Count(trials, &DemoTrial::success);
  json["walked"] = Count(trials, &DemoTrial::walked);
  json["turned"] = Count(trials, &DemoTrial::turned);
  json["responded_within_1s"] = Count(trials, &DemoTrial::responded_within_1s);
  json["median_response_s"] = MedianResponse(trials);
  for (const DemoTrial& t : trials) {
    json["runs"].push_back({{"seed", t.seed},
                            {"walk_advance_m", t.walk_advance_m},
                            {"turn_deg", t.turn_deg},
                            {"waved_right", t.waved_right},
                            {"response_s", t.response_s},
                            {"appended_latents", t.appended_latents},
                            {"success", t.success()}});
  }
  return json.dump(2) + "\n";
}

std::string DemoReportMarkdown(const std::vector<DemoTrial>& trials) {
  int waved = 0;
  for (const DemoTrial& t : trials) waved += t.waved_right ? 1 : 0;
  const std::string n = " / " + std::to_string(trials.size());
  std::string md = "### The README demo\n\n\"" + std::string(kDemoFirstPrompt) + "\", then \"" +
                   kDemoAppendedPrompt +
                   "\" appended, 5 s each (launch/run.sh): a walk of >= 1 m, then a left turn of "
                   "45-135 deg and a right-hand wave within the appended prompt's 5 s.\n\n";
  md +=
      "| seeds | walk >= 1 m | left turn 45-135 deg | right-hand wave | all three | answers "
      "within 1 s | median answer |\n| ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n";
  const double median = MedianResponse(trials);
  md += "| " + std::to_string(trials.size()) + " | " +
        std::to_string(Count(trials, &DemoTrial::walked)) + n + " | " +
        std::to_string(Count(trials, &DemoTrial::turned)) + n + " | " + std::to_string(waved) + n +
        " | " + std::to_string(Count(trials, &DemoTrial::success)) + n + " | " +
        std::to_string(Count(trials, &DemoTrial::responded_within_1s)) + n + " | " +
        (median < 0 ? std::string("none") : Fixed(median, 2) + " s") + " |\n";
  return md;
}

}  // namespace kinema::model
