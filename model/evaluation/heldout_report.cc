#include "model/evaluation/heldout_report.h"

#include <nlohmann/json.hpp>

#include "model/evaluation/parts.h"
#include "model/evaluation/prompt_probes.h"

namespace kinema::model {
namespace {

std::string Rule(const std::string& group) {
  if (group == "sequence") return "each part on its own stretch of the motion, in order";
  if (group == "simultaneous") return "both parts on one window of >= 2 s";
  if (group == "amounts")
    return "the single-family prompts that state an angle, count, distance, "
           "speed, side or direction";
  if (group == "overall") return "every run";
  return PromptProbeRule(group);
}

}  // namespace

std::string HeldOutReportJson(const std::vector<HeldOutPromptResult>& results,
                              const HeldOutOptions& options) {
  nlohmann::json json = {{"prompts", options.prompts},
                         {"seeds", options.seeds},
                         {"seed", options.seed},
                         {"groups", nlohmann::json::array()},
                         {"runs", nlohmann::json::array()}};
  for (const HeldOutGroup& g : SummariseHeldOut(results)) {
    json["groups"].push_back(
        {{"group", g.name}, {"runs", g.runs}, {"successes", g.successes}, {"ended", g.ended}});
  }
  for (const HeldOutPromptResult& r : results) {
    for (const HeldOutTrial& t : r.trials) {
      json["runs"].push_back({{"family", r.prompt.family},
                              {"line", r.prompt.line},
                              {"prompt", r.prompt.text},
                              {"seed", t.seed},
                              {"latents", t.latents},
                              {"ended", t.ended},
                              {"success", t.result.success},
                              {"value", t.result.value},
                              {"detail", t.result.detail},
                              {"cruising_speed", t.cruising_speed}});
    }
  }
  const SpeedWords speeds = MeasureSpeedWords(results);
  json["speed_words"] = {{"slow", speeds.slow},
                         {"plain", speeds.plain},
                         {"fast", speeds.fast},
                         {"slow_runs", speeds.slow_runs},
                         {"plain_runs", speeds.plain_runs},
                         {"fast_runs", speeds.fast_runs},
                         {"ordered", speeds.ordered()}};
  return json.dump(1) + "\n";
}

std::string HeldOutReportMarkdown(const std::vector<HeldOutPromptResult>& results,
                                  const HeldOutOptions& options) {
  using evaluation_parts::Fixed;
  std::string md = "### Held-out prompts\n\n" + std::to_string(results.size()) + " prompts of `" +
                   options.prompts + "`, written unlike the training captions, at " +
                   std::to_string(options.seeds) + (options.seeds == 1 ? " seed" : " seeds") +
                   " each; each run judged by its family's probe (its stated amount too).\n\n"
                   "| group | success rule | runs | success | ended by the end latent |\n"
                   "| --- | --- | ---: | ---: | ---: |\n";
  for (const HeldOutGroup& g : SummariseHeldOut(results)) {
    if (g.runs == 0) continue;
    const bool total = g.name == "overall";
    md += "| " + (total ? "**overall**" : g.name) + " | " + Rule(g.name) + " | " +
          std::to_string(g.runs) + " | " + Fixed(100.0 * g.rate(), 1) + " % | " +
          Fixed(100.0 * g.ended / g.runs, 1) + " % |\n";
  }
  const SpeedWords speeds = MeasureSpeedWords(results);
  if (speeds.slow_runs > 0 && speeds.plain_runs > 0 && speeds.fast_runs > 0) {
    md += "\nSpeed words: the median cruising speed of walk_forward runs that say slow " +
          Fixed(speeds.slow, 2) + " m/s (" + std::to_string(speeds.slow_runs) + "), no speed " +
          Fixed(speeds.plain, 2) + " m/s (" + std::to_string(speeds.plain_runs) + "), fast " +
          Fixed(speeds.fast, 2) + " m/s (" + std::to_string(speeds.fast_runs) +
          "): " + (speeds.ordered() ? "in order" : "NOT in order") + ".\n";
  }
  return md;
}

}  // namespace kinema::model
