#include "model/evaluation/heldout_evaluation.h"

#include <map>
#include <stdexcept>

#include "model/evaluation/motion_measures.h"
#include "model/evaluation/parts.h"
#include "model/evaluation/prompt_probes.h"

namespace kinema::model {

using evaluation_parts::Generate;
using evaluation_parts::Generation;
using evaluation_parts::Poses;
using evaluation_parts::RunParallel;
using evaluation_parts::Say;

std::vector<HeldOutPromptResult> EvaluateHeldOutPrompts(const MotionStreamer& model,
                                                        const HeldOutOptions& options,
                                                        const EvaluationProgress& progress) {
  if (options.seeds < 1 || options.threads < 1 || options.max_latents < 0) {
    throw std::invalid_argument(
        "held-out prompts: seeds and threads must be >= 1, max_latents >= 0");
  }
  const std::vector<HeldOutPrompt> prompts = LoadPromptSet(options.prompts);
  Say(progress, "held-out prompts: " + std::to_string(prompts.size()) + " in " + options.prompts +
                    ", " + std::to_string(options.seeds) + " seeds each");
  const int max_latents = evaluation_parts::GenerationLatents(model, options.max_latents);
  std::vector<HeldOutPromptResult> results(prompts.size());
  for (size_t p = 0; p < prompts.size(); ++p) {
    results[p].prompt = prompts[p];
    results[p].trials.resize(static_cast<size_t>(options.seeds));
  }
  const int64_t runs = static_cast<int64_t>(prompts.size()) * options.seeds;
  const double fps = 30.0;
  RunParallel(runs, options.threads, "held-out prompts", progress, [&](int64_t i) {
    const size_t p = static_cast<size_t>(i / options.seeds);
    HeldOutTrial& trial = results[p].trials[static_cast<size_t>(i % options.seeds)];
    trial.seed = options.seed * 1000003 + static_cast<uint64_t>(i);
    const Generation generation = Generate(model, {prompts[p].text}, trial.seed, max_latents);
    trial.latents = generation.latents;
    trial.ended = generation.ended;
    const std::vector<SmplPose> poses = Poses(generation.frames, model.config().tae.frame_dim);
    trial.result = ProbePrompt(prompts[p], poses, fps);
    // Only the walks' speeds are read (MeasureSpeedWords).
    if (prompts[p].family == "walk_forward") {
      trial.cruising_speed = MeasureMotion(poses, fps).moving_speed;
    }
  });
  return results;
}

SpeedWords MeasureSpeedWords(const std::vector<HeldOutPromptResult>& results) {
  std::vector<double> slow, plain, fast;
  for (const HeldOutPromptResult& r : results) {
    if (r.prompt.family != "walk_forward") continue;
    const auto speed = r.prompt.params.find("speed");
    std::vector<double>& into = speed == r.prompt.params.end() ? plain
                                : speed->second == "slow"      ? slow
                                                               : fast;
    for (const HeldOutTrial& t : r.trials) into.push_back(t.cruising_speed);
  }
  SpeedWords words;
  words.slow = Percentile(slow, 0.5);
  words.plain = Percentile(plain, 0.5);
  words.fast = Percentile(fast, 0.5);
  words.slow_runs = static_cast<int64_t>(slow.size());
  words.plain_runs = static_cast<int64_t>(plain.size());
  words.fast_runs = static_cast<int64_t>(fast.size());
  return words;
}

std::vector<HeldOutGroup> SummariseHeldOut(const std::vector<HeldOutPromptResult>& results) {
  std::vector<HeldOutGroup> groups;
  std::map<std::string, size_t> index;
  const auto group = [&](const std::string& name) -> HeldOutGroup& {
    const auto [it, added] = index.emplace(name, groups.size());
    if (added) groups.push_back({name, 0, 0, 0});
    return groups[it->second];
  };
  for (const auto& [family, keys] : PromptFamilies()) group(family);
  group("sequence");
  group("simultaneous");
  group("amounts");
  group("overall");
  for (const HeldOutPromptResult& r : results) {
    std::vector<HeldOutGroup*> into = {&group(r.prompt.family), &group("overall")};
    if (r.prompt.parts.empty() && !r.prompt.params.empty()) into.push_back(&group("amounts"));
    for (const HeldOutTrial& trial : r.trials) {
      for (HeldOutGroup* g : into) {
        ++g->runs;
        g->successes += trial.result.success ? 1 : 0;
        g->ended += trial.ended ? 1 : 0;
      }
    }
  }
  return groups;
}

}  // namespace kinema::model
