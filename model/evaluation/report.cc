// The evaluation report as JSON (every trial) and Markdown (tables against the default model's
// targets).
#include "model/evaluation/report.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "model/evaluation/parts.h"

namespace kinema::model {
namespace {

using evaluation_parts::Fixed;

// The default model's targets (model/README.md, "kinema_evaluate").
constexpr double kRealClipMpjpeTargetMm = 40.0;
constexpr double kRealClipWindowTargetMm = 100.0;  // global MPJPE over 2 s windows
constexpr double kOverallSuccessTarget = 0.80;
constexpr double kFamilySuccessTarget = 0.60;
constexpr double kStopRateTarget = 0.95;
constexpr double kRealtimeTarget = 10.0;

std::string Percent(double fraction) { return Fixed(100.0 * fraction, 1) + " %"; }

const char* Verdict(bool ok) { return ok ? "met" : "**missed**"; }

// Text for a Markdown table cell: '|' would end the cell.
std::string TableCell(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '|') out += '\\';
    out += c;
  }
  return out;
}

int SmoothCount(const EvaluationReport& report) {
  int smooth = 0;
  for (const ContinuationTrial& t : report.continuation) smooth += t.smooth() ? 1 : 0;
  return smooth;
}

int InOrderCount(const EvaluationReport& report) {
  int in_order = 0;
  for (const ContinuationTrial& t : report.continuation) {
    in_order += t.first_ok && t.second_ok ? 1 : 0;
  }
  return in_order;
}

std::string ReconstructionSection(const EvaluationReport& report) {
  std::string md = "## TAE reconstruction (encode -> decode)\n\n";
  md +=
      "| data | clips | frames | MPJPE (mm) | root-aligned (mm) | global, 2 s windows (mm) |\n| "
      "--- | ---: | ---: | ---: | ---: | ---: |\n";
  for (const MpjpeResult& r : report.reconstruction) {
    md += "| " + r.source + " | " + std::to_string(r.clips) + " | " + std::to_string(r.frames) +
          " | " + Fixed(r.mpjpe_mm, 1) + " | " + Fixed(r.root_aligned_mm, 1) + " | " +
          (r.windows > 0 ? Fixed(r.window_global_mm, 1) + " (" + std::to_string(r.windows) + ")"
                         : std::string("-")) +
          " |\n";
  }
  md +=
      "\nMPJPE over the 22 joints' global positions; root-aligned: after subtracting each "
      "frame's pelvis; 2 s windows: the global MPJPE of consecutive 2 s windows of a real clip, "
      "each encoded and decoded on its own (target <= " +
      Fixed(kRealClipWindowTargetMm, 0) +
      " mm). Target on the real clips: <= " + Fixed(kRealClipMpjpeTargetMm, 0) +
      " mm (the published TAE: 22.9 mm on HumanML3D). " +
      (report.real_clip_from > 0.0
           ? "The TAE was tuned on the first " + Fixed(100.0 * report.real_clip_from, 0) +
                 " % of each real clip (kinema_train decoder); the figures are on the rest, "
                 "which no training step saw.\n\n"
           : std::string("The real clips are not used in training.\n\n"));
  return md;
}

// The median of the probe's measure over a family's trials (0 without trials).
double MedianValue(const FamilyResult& family) {
  std::vector<double> values;
  for (const PromptTrial& t : family.trials) values.push_back(t.result.value);
  std::sort(values.begin(), values.end());
  return values.empty() ? 0.0 : values[values.size() / 2];
}

std::string PromptFollowingSection(const EvaluationReport& report) {
  std::string md = "## Prompt following (held-out phrasings)\n\n";
  md +=
      "Captions no training caption uses: half with held-out verbs and constructions (\"unseen "
      "words\", e.g. \"an individual leaps in place\"), half training verb phrases under the "
      "held-out subjects (\"unseen sentence\", e.g. \"a human jumps in place\"). The value "
      "column is the median of the probe's measure (m, degrees or a fraction of frames).\n\n";
  md +=
      "| family | success rule | runs | success | unseen words | unseen sentence | median value "
      "| target >= 60 % |\n| --- | --- | ---: | ---: | ---: | ---: | ---: | --- |\n";
  for (const FamilyResult& f : report.families) {
    md += "| " + f.family + " | " + TableCell(f.criterion) + " | " +
          std::to_string(f.trials.size()) + " | " + Percent(f.success_rate()) + " | " +
          Percent(f.success_rate("unseen words")) + " | " +
          Percent(f.success_rate("unseen sentence")) + " | " + Fixed(MedianValue(f), 2) + " | " +
          Verdict(f.success_rate() >= kFamilySuccessTarget) + " |\n";
  }
  md += "| **overall** | | | " + Percent(report.overall_success_rate()) +
        " | | | | >= 80 %: " + Verdict(report.overall_success_rate() >= kOverallSuccessTarget) +
        " |\n\n";
  return md;
}

std::string ContinuationSection(const EvaluationReport& report) {
  std::string md =
      "## Streaming continuation (\"a person walks forward\", then \"a person turns left\")\n\n";
  md += "Both behaviours in order (walk >= 1 m before the switch, >= 45 deg left after): " +
        std::to_string(InOrderCount(report)) + " / " + std::to_string(report.continuation.size()) +
        ". Switch without a discontinuity (peak joint speed within +-4 frames of the switch <= "
        "the peak elsewhere in the stream): " +
        std::to_string(SmoothCount(report)) + " / " + std::to_string(report.continuation.size()) +
        ".\n\n";
  if (report.continuation.empty()) return md;
  md +=
      "| seed | walked first | heading change after the switch (deg, left +) | latents after "
      "| ended | smooth |\n| ---: | --- | ---: | ---: | --- | --- |\n";
  for (const ContinuationTrial& t : report.continuation) {
    md += "| " + std::to_string(t.seed) + " | " + (t.first_ok ? "yes" : "no") + " | " +
          Fixed(t.yaw_after_deg, 1) + " | " + std::to_string(t.latents_after) + " | " +
          (t.second_ended ? "yes" : "no") + " | " + (t.smooth() ? "yes" : "no") + " |\n";
  }
  return md + "\n";
}

std::string StopSection(const EvaluationReport& report) {
  return "## Stop\n\n" + std::to_string(report.stop_ended) + " of " +
         std::to_string(report.stop_trials) +
         " single-prompt generations ended via the end latent before the block size: " +
         Percent(report.stop_rate()) +
         " (target >= 95 %: " + Verdict(report.stop_rate() >= kStopRateTarget) + ").\n\n";
}

std::string FootSlidingSection(const EvaluationReport& report) {
  return "## Foot sliding\n\nMean horizontal speed of toe joints within 2 cm of the floor in two "
         "consecutive frames: generated walks (the walk_forward prompts) " +
         Fixed(report.generated_walk_sliding_cm_s, 2) + " cm/s (" +
         std::to_string(report.generated_walks) + " walks), training walks " +
         Fixed(report.data_walk_sliding_cm_s, 2) + " cm/s (" + std::to_string(report.data_walks) +
         " clips).\n\n";
}

std::string SpeedSection(const EvaluationReport& report) {
  std::string md =
      "## Speed (one stream)\n\n| threads | ms/latent p50 | p95 | real-time factor | target >= 10x "
      "|\n| ---: | ---: | ---: | ---: | --- |\n";
  for (const SpeedResult& s : report.speed) {
    md += "| " + std::to_string(s.threads) + " | " + Fixed(s.ms_per_latent_p50, 1) + " | " +
          Fixed(s.ms_per_latent_p95, 1) + " | " + Fixed(s.realtime_factor, 1) + "x | " +
          (s.threads == 2 ? Verdict(s.realtime_factor >= kRealtimeTarget) : "") + " |\n";
  }
  return md + "\nA latent is 4 frames = 133 ms of motion at 30 fps.\n";
}

}  // namespace

std::string EvaluationReportJson(const EvaluationReport& report) {
  nlohmann::json json;
  json["model"] = report.model;
  json["seconds"] = report.seconds;
  for (const MpjpeResult& r : report.reconstruction) {
    json["real_clip_from"] = report.real_clip_from;
    json["reconstruction"].push_back({{"source", r.source},
                                      {"clips", r.clips},
                                      {"frames", r.frames},
                                      {"mpjpe_mm", r.mpjpe_mm},
                                      {"root_aligned_mpjpe_mm", r.root_aligned_mm},
                                      {"window_2s_global_mpjpe_mm", r.window_global_mm},
                                      {"windows_2s", r.windows}});
  }
  json["prompt_following"]["overall_success_rate"] = report.overall_success_rate();
  for (const FamilyResult& family : report.families) {
    nlohmann::json f = {{"family", family.family},
                        {"criterion", family.criterion},
                        {"trials", family.trials.size()},
                        {"successes", family.successes()},
                        {"success_rate", family.success_rate()}};
    for (const PromptTrial& t : family.trials) {
      f["runs"].push_back({{"caption", t.caption},
                           {"phrasing", t.phrasing},
                           {"seed", t.seed},
                           {"latents", t.latents},
                           {"ended", t.ended},
                           {"success", t.result.success},
                           {"value", t.result.value},
                           {"detail", t.result.detail}});
    }
    json["prompt_following"]["families"].push_back(f);
  }
  json["continuation"]["streams"] = report.continuation.size();
  json["continuation"]["both_in_order"] = InOrderCount(report);
  json["continuation"]["smooth_switch"] = SmoothCount(report);
  for (const ContinuationTrial& t : report.continuation) {
    json["continuation"]["runs"].push_back({{"seed", t.seed},
                                            {"switch_frame", t.switch_frame},
                                            {"walked_first", t.first_ok},
                                            {"turned_left_after", t.second_ok},
                                            {"yaw_after_deg", t.yaw_after_deg},
                                            {"latents_after", t.latents_after},
                                            {"second_ended", t.second_ended},
                                            {"switch_peak_joint_speed", t.switch_peak_speed},
                                            {"other_peak_joint_speed", t.other_peak_speed}});
  }
  json["stop"] = {{"generations", report.stop_trials},
                  {"ended_by_end_latent", report.stop_ended},
                  {"rate", report.stop_rate()}};
  json["foot_sliding_cm_s"] = {{"generated_walks", report.generated_walks},
                               {"generated", report.generated_walk_sliding_cm_s},
                               {"generated_floor_samples", report.generated_floor_samples},
                               {"training_walks", report.data_walks},
                               {"training_data", report.data_walk_sliding_cm_s},
                               {"training_floor_samples", report.data_floor_samples}};
  for (const SpeedResult& s : report.speed) {
    json["speed"].push_back({{"threads", s.threads},
                             {"ms_per_latent_p50", s.ms_per_latent_p50},
                             {"ms_per_latent_p95", s.ms_per_latent_p95},
                             {"realtime_factor", s.realtime_factor}});
  }
  return json.dump(2) + "\n";
}

std::string EvaluationReportMarkdown(const EvaluationReport& report) {
  return "# Evaluation of " + report.model + "\n\nWritten by `kinema_evaluate` in " +
         Fixed(report.seconds, 0) +
         " s. Targets: the default model's (model/README.md); every run is in the JSON "
         "report.\n\n" +
         ReconstructionSection(report) + PromptFollowingSection(report) +
         ContinuationSection(report) + StopSection(report) + FootSlidingSection(report) +
         SpeedSection(report);
}

void WriteReportFile(const std::string& path, const std::string& text) {
  const std::filesystem::path file(path);
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path());
  std::ofstream out(file, std::ios::binary);
  out << text;
  if (!out) throw std::runtime_error(path + ": cannot write");
}

}  // namespace kinema::model
