// The held-out prompts' evaluation on a tiny random-weight model: every prompt generated at every
// seed and probed, and the runs summed per family, composition, amounts and overall.
#include "model/evaluation/heldout_evaluation.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "model/evaluation/heldout_report.h"
#include "model/random_model.h"
#include "model/torch/motionstreamer.h"
#include "tests/model/training_fixture.h"

namespace kinema::model {
namespace {

TEST(HeldOutEvaluationTest, EveryPromptIsGeneratedAtEverySeedAndSummed) {
  const std::string dir = testing::TempFolder("heldout");
  ModelBundle bundle = LoadModelBundle(WriteRandomModel(testing::TinyConfig(), dir + "/model", {}));
  bundle.text_encoder = {"hashing", ""};
  LoadOptions load;
  load.intra_op_threads = 2;
  const std::unique_ptr<MotionStreamer> model = MotionStreamer::Load(bundle, load);
  std::ofstream(dir + "/prompts.tsv")
      << "# a few prompts\n"
         "walk_forward\t-\tshe heads forward\n"
         "walk_forward\tspeed=slow\tshe heads forward slowly\n"
         "walk_forward\tspeed=fast\tshe hurries forward\n"
         "turn_left\tangle_deg=90\ta quarter turn to the left\n"
         "sequence\tparts=walk_forward>turn_left\twalks, then turns left\n"
         "simultaneous\tparts=walk_forward+wave_right\twalks while waving\n";
  HeldOutOptions options;
  options.prompts = dir + "/prompts.tsv";
  options.seeds = 2;
  options.max_latents = 4;
  int lines = 0;
  const std::vector<HeldOutPromptResult> results =
      EvaluateHeldOutPrompts(*model, options, [&](const std::string&) { ++lines; });
  EXPECT_GT(lines, 1);
  ASSERT_EQ(results.size(), 6u);
  for (const HeldOutPromptResult& r : results) {
    ASSERT_EQ(r.trials.size(), 2u) << r.prompt.text;
    EXPECT_NE(r.trials[0].seed, r.trials[1].seed);
    for (const HeldOutTrial& trial : r.trials) {
      EXPECT_GT(trial.latents, 0);
      EXPECT_LE(trial.latents, 4);
      EXPECT_FALSE(trial.result.detail.empty());
    }
  }
  const std::vector<HeldOutGroup> groups = SummariseHeldOut(results);
  ASSERT_EQ(groups.size(), PromptFamilies().size() + 4);
  const auto find = [&](const std::string& name) {
    for (const HeldOutGroup& g : groups) {
      if (g.name == name) return g;
    }
    ADD_FAILURE() << "no group " << name;
    return HeldOutGroup{};
  };
  EXPECT_EQ(find("overall").runs, 12);
  EXPECT_EQ(find("walk_forward").runs, 6);
  EXPECT_EQ(find("sequence").runs, 2);
  EXPECT_EQ(find("simultaneous").runs, 2);
  EXPECT_EQ(find("amounts").runs, 6);  // the quarter turn, the slow and the fast walk
  EXPECT_EQ(find("jog").runs, 0);
  int64_t successes = 0;
  for (const HeldOutPromptResult& r : results) {
    for (const HeldOutTrial& t : r.trials) successes += t.result.success ? 1 : 0;
  }
  EXPECT_EQ(find("overall").successes, successes);

  const std::string markdown = HeldOutReportMarkdown(results, options);
  EXPECT_NE(markdown.find("6 prompts of `" + options.prompts + "`"), std::string::npos) << markdown;
  EXPECT_NE(markdown.find("at 2 seeds each"), std::string::npos) << markdown;
  EXPECT_NE(markdown.find("| **overall** | every run | 12 |"), std::string::npos) << markdown;
  EXPECT_NE(markdown.find("| sequence |"), std::string::npos) << markdown;
  EXPECT_EQ(markdown.find("| jog |"), std::string::npos) << "groups without runs are left out";
  const nlohmann::json json = nlohmann::json::parse(HeldOutReportJson(results, options));
  EXPECT_EQ(json.at("runs").size(), 12u);
  EXPECT_EQ(json.at("runs")[8].at("family"), "sequence");
  EXPECT_EQ(json.at("runs")[8].at("line"), 6);
  const SpeedWords speeds = MeasureSpeedWords(results);
  EXPECT_EQ(speeds.slow_runs, 2);
  EXPECT_EQ(speeds.plain_runs, 2);
  EXPECT_EQ(speeds.fast_runs, 2);
  EXPECT_EQ(json.at("speed_words").at("ordered"), speeds.ordered());
  EXPECT_NE(markdown.find("Speed words: the median cruising speed of walk_forward runs that say"),
            std::string::npos)
      << markdown;
  EXPECT_EQ(json.at("groups").size(), groups.size());

  options.seeds = 0;
  EXPECT_THROW(EvaluateHeldOutPrompts(*model, options), std::invalid_argument);
  options.seeds = 1;
  options.prompts = dir + "/missing.tsv";
  EXPECT_THROW(EvaluateHeldOutPrompts(*model, options), PromptSetError);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace kinema::model
