// The README demo's evaluation on a tiny random-weight model: every seed runs both prompts for
// at most their 5 s, and the reports carry every trial.
#include "model/evaluation/demo_evaluation.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "model/random_model.h"
#include "model/torch/motionstreamer.h"
#include "tests/model/training_fixture.h"

namespace kinema::model {
namespace {

TEST(DemoEvaluationTest, EverySeedRunsBothPromptsForAtMostTheirFiveSeconds) {
  const std::string dir = testing::TempFolder("demo");
  ModelBundle bundle = LoadModelBundle(WriteRandomModel(testing::TinyConfig(), dir + "/model", {}));
  bundle.text_encoder = {"hashing", ""};
  LoadOptions load;
  load.intra_op_threads = 2;
  const std::unique_ptr<MotionStreamer> model = MotionStreamer::Load(bundle, load);
  int lines = 0;
  const std::vector<DemoTrial> trials =
      EvaluateDemo(*model, 3, 11, 2, [&](const std::string&) { ++lines; });
  EXPECT_GT(lines, 0);
  ASSERT_EQ(trials.size(), 3u);
  const int five_seconds =
      static_cast<int>(std::ceil(5.0 * 30.0 / model->config().tae.frames_per_latent() - 1e-4));
  for (size_t i = 0; i < trials.size(); ++i) {
    EXPECT_EQ(trials[i].seed, 11 + i);
    EXPECT_GT(trials[i].appended_latents, 0);
    EXPECT_LE(trials[i].appended_latents, five_seconds);
    EXPECT_LE(trials[i].response_s, 5.0);
  }
  const nlohmann::json json = nlohmann::json::parse(DemoReportJson(trials));
  EXPECT_EQ(json.at("trials"), 3);
  EXPECT_EQ(json.at("runs").size(), 3u);
  EXPECT_EQ(json.at("prompts").at(1), kDemoAppendedPrompt);
  const std::string md = DemoReportMarkdown(trials);
  EXPECT_NE(md.find("| 3 | "), std::string::npos) << md;
  EXPECT_TRUE(EvaluateDemo(*model, 0, 1, 2).empty());
}

}  // namespace
}  // namespace kinema::model
