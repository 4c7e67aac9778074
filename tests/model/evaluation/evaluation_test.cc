// The evaluation (model/evaluation/evaluation.h): its probes judge the procedural data set's own
// clips correctly, and a whole evaluation of a small random model produces a complete report.
#include "model/evaluation/evaluation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "model/dataset/clip.h"
#include "model/evaluation/parts.h"
#include "model/evaluation/report.h"
#include "model/model_config.h"
#include "model/random_model.h"
#include "model/torch/motionstreamer.h"
#include "tests/model/training_fixture.h"

namespace kinema::model {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::vector<SmplPose> Synthesize(const std::string& family, const MotionParams& params) {
  ClipSpec spec;
  spec.segments.push_back({family, params});
  return SynthesizeClip(spec).poses;
}

ProbeResult Probe(const std::string& name, const std::vector<SmplPose>& poses) {
  for (const ProbedFamily& family : ProbedFamilies()) {
    if (family.name == name) return family.probe(poses, 30.0);
  }
  ADD_FAILURE() << "no probe " << name;
  return {};
}

std::vector<SmplPose> Standing() {
  IdleParams idle;
  idle.duration = 4.0;
  return Synthesize("stand_idle", idle);
}

TEST(EvaluationProbeTest, WalkForwardNeedsOneMetreAlongTheFacing) {
  LocomotionParams walk;
  walk.duration = 4.0;
  const ProbeResult forward = Probe("walk_forward", Synthesize("walk_forward", walk));
  EXPECT_TRUE(forward.success) << forward.detail;
  EXPECT_GT(forward.value, 2.0);
  walk.direction = TravelDirection::kBackward;
  walk.speed = 0.8;
  const ProbeResult backward = Probe("walk_forward", Synthesize("walk_backward", walk));
  EXPECT_FALSE(backward.success) << backward.detail;
  EXPECT_LT(backward.value, 0.0);
  EXPECT_FALSE(Probe("walk_forward", Standing()).success);
}

TEST(EvaluationProbeTest, TurnLeftNinetyAcceptsOnlyALeftQuarterTurn) {
  TurnParams turn;
  turn.angle = kPi / 2.0;
  const ProbeResult left = Probe("turn_left_90", Synthesize("turn_in_place", turn));
  EXPECT_TRUE(left.success) << left.detail;
  EXPECT_NEAR(left.value, 90.0, 15.0);
  turn.angle = -kPi / 2.0;
  EXPECT_FALSE(Probe("turn_left_90", Synthesize("turn_in_place", turn)).success);
  turn.angle = kPi;
  EXPECT_FALSE(Probe("turn_left_90", Synthesize("turn_in_place", turn)).success);
}

TEST(EvaluationProbeTest, SpinNeedsThreeHundredDegreesAndUnwrapsTheHeading) {
  TurnParams spin;
  spin.spin = true;
  spin.angle = -2.0 * kPi;
  const std::vector<SmplPose> poses = Synthesize("spin", spin);
  const ProbeResult result = Probe("spin", poses);
  EXPECT_TRUE(result.success) << result.detail;
  EXPECT_NEAR(result.value, 360.0, 30.0);
  const std::vector<double> yaw = UnwrappedYaw(poses);
  EXPECT_LT(yaw.back() - yaw.front(), -1.7 * kPi);  // clockwise: negative, past -pi unwrapped
  TurnParams quarter;
  EXPECT_FALSE(Probe("spin", Synthesize("turn_in_place", quarter)).success);
}

TEST(EvaluationProbeTest, JumpAndSquatMeasureThePelvisFromStanding) {
  JumpParams jump;
  jump.height = 0.2;
  EXPECT_TRUE(Probe("jump", Synthesize("jump_in_place", jump)).success);
  SquatParams squat;
  squat.depth = 0.4;
  const std::vector<SmplPose> squatting = Synthesize("squat", squat);
  const ProbeResult deep = Probe("squat", squatting);
  EXPECT_TRUE(deep.success) << deep.detail;
  EXPECT_NEAR(deep.value, 0.4, 0.08);
  EXPECT_FALSE(Probe("jump", squatting).success);  // going down is not a jump
  squat.depth = 0.15;
  EXPECT_FALSE(Probe("squat", Synthesize("squat", squat)).success);
  EXPECT_FALSE(Probe("jump", Standing()).success);
  EXPECT_FALSE(Probe("squat", Standing()).success);
  // Broken motion is not a jump or a squat: a pelvis 3 m up, or 3 m under the floor.
  std::vector<SmplPose> flying = Standing();
  for (size_t i = 30; i < 40; ++i) flying[i].positions[0].y() += 3.0;
  EXPECT_FALSE(Probe("jump", flying).success);
  std::vector<SmplPose> sinking = Standing();
  for (size_t i = 30; i < 40; ++i) sinking[i].positions[0].y() -= 3.0;
  EXPECT_FALSE(Probe("squat", sinking).success);
}

TEST(EvaluationProbeTest, WaveRightHandNeedsTheRightHandUpAndSwinging) {
  WaveParams wave;
  wave.hand = Side::kRight;
  wave.waves = 5;
  const ProbeResult right = Probe("wave_right_hand", Synthesize("wave", wave));
  EXPECT_TRUE(right.success) << right.detail;
  wave.hand = Side::kLeft;
  const ProbeResult left = Probe("wave_right_hand", Synthesize("wave", wave));
  EXPECT_FALSE(left.success) << left.detail;
  RaiseArmsParams raise;  // both arms overhead, held still: raised but not waving
  raise.hold = 3.0;
  const ProbeResult raised = Probe("wave_right_hand", Synthesize("raise_arms", raise));
  EXPECT_FALSE(raised.success) << raised.detail;
  EXPECT_GT(raised.value, 0.3);
}

TEST(EvaluationProbeTest, EmptyMotionFailsEveryProbe) {
  for (const ProbedFamily& family : ProbedFamilies()) {
    EXPECT_FALSE(family.probe({}, 30.0).success) << family.name;
  }
}

// The protocol: at least 20 held-out captions per family, about half of them with words
// no training caption uses.
TEST(EvaluationCaptionsTest, EveryFamilyHasTwentyDistinctHeldOutCaptions) {
  for (const ProbedFamily& family : ProbedFamilies()) {
    for (uint64_t seed : {1, 2}) {
      const auto captions = evaluation_parts::HeldOutCaptions(family, 20, seed);
      std::set<std::string> distinct;
      int unseen_words = 0;
      for (const auto& [caption, tier] : captions) {
        distinct.insert(caption);
        unseen_words += tier == "unseen words";
      }
      EXPECT_EQ(captions.size(), 20u) << family.name << " seed " << seed;
      EXPECT_EQ(distinct.size(), captions.size()) << family.name;
      EXPECT_GE(unseen_words, 8) << family.name;
    }
  }
}

TEST(EvaluationTest, EvaluatesASmallRandomModelIntoACompleteReport) {
  const std::string dir = testing::TempFolder("evaluation");
  const std::string dataset = testing::MakeSmallDataset(dir + "/dataset", 60);
  ModelBundle bundle = LoadModelBundle(WriteRandomModel(testing::TinyConfig(), dir + "/model", {}));
  bundle.text_encoder = {"hashing", ""};  // every held-out caption must encode
  LoadOptions load;
  load.intra_op_threads = 2;
  const std::unique_ptr<MotionStreamer> model = MotionStreamer::Load(bundle, load);

  EvaluationOptions options;
  options.dataset = dataset;
  options.real_clips = {std::string(KINEMA_SHARED_DIR) + "/data/clip_000000_272.npy"};
  options.tae_clips = 3;
  options.captions_per_family = 2;
  options.seeds_per_caption = 1;
  options.continuation_streams = 2;
  options.sliding_reference_clips = 5;
  options.speed_latents = 3;
  int lines = 0;
  const EvaluationReport report =
      EvaluateModel(*model, "tiny", options, [&](const std::string&) { ++lines; });
  EXPECT_GT(lines, 5);

  ASSERT_EQ(report.reconstruction.size(), 2u);
  EXPECT_GE(report.reconstruction[0].clips, 1);  // the test split's first (up to) 3 clips
  EXPECT_LE(report.reconstruction[0].clips, 3);
  EXPECT_EQ(report.reconstruction[1].source, "clip_000000_272.npy (60 fps, resampled to 30)");
  EXPECT_EQ(report.reconstruction[1].frames, 644 / 4 * 4);  // 1287 frames at 60 fps -> 644
  EXPECT_GT(report.reconstruction[1].mpjpe_mm, 0.0);        // random weights reconstruct nothing
  EXPECT_EQ(report.reconstruction[1].windows, 644 / 60);    // whole 2 s windows
  EXPECT_GT(report.reconstruction[1].window_global_mm, 0.0);
  EXPECT_EQ(report.reconstruction[0].windows, 0);  // only real clips are windowed
  ASSERT_EQ(report.families.size(), 6u);
  int64_t runs = 0;
  for (const FamilyResult& family : report.families) {
    EXPECT_GE(family.trials.size(), 2u) << family.family;
    runs += family.trials.size();
    for (const PromptTrial& trial : family.trials) {
      EXPECT_FALSE(trial.caption.empty());
      EXPECT_TRUE(trial.phrasing == "unseen words" || trial.phrasing == "unseen sentence");
      EXPECT_GT(trial.latents, 0);
      EXPECT_FALSE(trial.result.detail.empty());
    }
  }
  EXPECT_EQ(report.stop_trials, runs);
  EXPECT_EQ(report.stop_ended, 0);  // a random model never reaches its end latent
  ASSERT_EQ(report.continuation.size(), 2u);
  EXPECT_GT(report.continuation[0].switch_frame, 0);
  EXPECT_GT(report.generated_walks, 0);
  EXPECT_EQ(report.data_walks, 5);
  EXPECT_GT(report.data_floor_samples, 100);  // planted toes of the generator's walks
  EXPECT_GE(report.data_walk_sliding_cm_s, 0.0);
  EXPECT_LT(report.data_walk_sliding_cm_s, 5.0);
  ASSERT_EQ(report.speed.size(), 2u);
  EXPECT_GT(report.speed[1].realtime_factor, 0.0);

  const nlohmann::json json = nlohmann::json::parse(EvaluationReportJson(report));
  EXPECT_EQ(json["prompt_following"]["families"].size(), 6u);
  EXPECT_EQ(json["stop"]["generations"].get<int64_t>(), runs);
  const std::string markdown = EvaluationReportMarkdown(report);
  EXPECT_NE(markdown.find("| walk_forward |"), std::string::npos);
  EXPECT_NE(markdown.find("clip_000000_272.npy"), std::string::npos);
  EXPECT_NE(markdown.find("**missed**"), std::string::npos);  // random weights miss targets
  std::filesystem::remove_all(dir);
}

TEST(EvaluationTest, ARealClipCanBeMeasuredOnItsHeldOutPartOnly) {
  const std::string dir = testing::TempFolder("evaluation-held-out");
  const std::string dataset = testing::MakeSmallDataset(dir + "/dataset", 60);
  ModelBundle bundle = LoadModelBundle(WriteRandomModel(testing::TinyConfig(), dir + "/model", {}));
  bundle.text_encoder = {"hashing", ""};
  const std::unique_ptr<MotionStreamer> model = MotionStreamer::Load(bundle);
  EvaluationOptions options;
  options.dataset = dataset;
  options.real_clips = {std::string(KINEMA_SHARED_DIR) + "/data/clip_000000_272.npy"};
  options.real_clip_from = 0.6;
  options.tae_clips = 1;
  options.captions_per_family = 1;
  options.seeds_per_caption = 1;
  options.continuation_streams = 0;
  options.sliding_reference_clips = 1;
  options.speed_latents = 1;
  options.speed_threads = {1};
  const EvaluationReport report = EvaluateModel(*model, "tiny", options);
  ASSERT_EQ(report.reconstruction.size(), 2u);
  // 644 frames at 30 fps; the last 644 - 386 = 258 are held out, whole latents of them: 256.
  EXPECT_EQ(report.reconstruction[1].frames, 256);
  EXPECT_NE(report.reconstruction[1].source.find("frames from 60 % on (held out)"),
            std::string::npos)
      << report.reconstruction[1].source;
  EXPECT_NE(EvaluationReportMarkdown(report).find("the figures are on the rest"),
            std::string::npos);
  options.real_clip_from = 1.0;
  EXPECT_THROW(EvaluateModel(*model, "tiny", options), std::invalid_argument);
  std::filesystem::remove_all(dir);
}

TEST(EvaluationTest, RejectsOptionsAndFilesThatCannotWork) {
  const std::string dir = testing::TempFolder("evaluation-bad");
  ModelBundle bundle = LoadModelBundle(WriteRandomModel(testing::TinyConfig(), dir + "/model", {}));
  bundle.text_encoder = {"hashing", ""};
  const std::unique_ptr<MotionStreamer> model = MotionStreamer::Load(bundle);
  EvaluationOptions options;
  EXPECT_THROW(EvaluateModel(*model, "m", options), std::invalid_argument);  // no data set
  options.dataset = dir;
  options.seeds_per_caption = 0;
  EXPECT_THROW(EvaluateModel(*model, "m", options), std::invalid_argument);
  options.seeds_per_caption = 1;
  options.real_clips = {dir + "/missing.npy"};
  try {
    EvaluateModel(*model, "m", options);
    ADD_FAILURE() << "a missing real clip was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("missing.npy"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace kinema::model
