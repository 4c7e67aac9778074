// The TAE trainer on real LibTorch and a small generated data set: the loss against a hand
// computation, a few dozen steps lowering it, bit-identical resuming, the latent extraction
// and its end latent, real clips among the windows, and clear errors for bad input.
#include "model/training/tae_training.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "model/checkpoint/safetensors.h"
#include "model/motion/motion_codec.h"
#include "model/motion/npy.h"
#include "model/motion/rotation.h"
#include "model/random_model.h"
#include "model/text/text_encoder.h"
#include "model/torch/motionstreamer.h"
#include "model/training/progress.h"
#include "tests/model/clip_data.h"
#include "tests/model/training_fixture.h"

namespace kinema::model {
namespace {

namespace fs = std::filesystem;
using testing::MakeSmallDataset;
using testing::TempFolder;
using testing::TinyConfig;

FloatArray Random(std::vector<int64_t> shape, std::mt19937& rng, float scale) {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  std::normal_distribution<float> normal(0.0f, scale);
  std::vector<float> v(static_cast<size_t>(n));
  for (float& x : v) x = normal(rng);
  return FloatArray(std::move(shape), std::move(v));
}

// The optimal-sigma Gaussian NLL summed over the elements whose last index is < dims.
double HandNll(const FloatArray& target, const FloatArray& prediction, int dims) {
  const int64_t f = target.shape.back();
  double squares = 0.0;
  int64_t count = 0;
  for (size_t i = 0; i < target.values.size(); ++i) {
    if (static_cast<int64_t>(i % f) >= dims) continue;
    const double e = target.values[i] - prediction.values[i];
    squares += e * e;
    ++count;
  }
  const double raw = std::log(std::sqrt(squares / count));
  const double log_sigma = -6.0 + std::log1p(std::exp(raw + 6.0));  // softclip below at -6
  const double sigma = std::exp(log_sigma);
  return 0.5 * squares / (sigma * sigma) + count * (log_sigma + 0.5 * std::log(2 * M_PI));
}

TEST(TaeTrainingTest, LossMatchesAHandComputation) {
  std::mt19937 rng(5);
  const FloatArray target = Random({2, 8, 272}, rng, 1.0f);
  for (float error_scale : {0.3f, 1e-4f}) {  // the second is below the sigma floor e^-6
    FloatArray prediction = target;
    const FloatArray error = Random({2, 8, 272}, rng, error_scale);
    for (size_t i = 0; i < prediction.values.size(); ++i) prediction.values[i] += error.values[i];
    const FloatArray mu = Random({2, 2, 16}, rng, 0.7f);
    const FloatArray logvar = Random({2, 2, 16}, rng, 0.5f);
    double kl = 0.0;
    for (size_t i = 0; i < mu.values.size(); ++i) {
      const double m = mu.values[i], lv = logvar.values[i];
      kl += -0.5 * (1 + lv - m * m - std::exp(lv));
    }
    kl /= 2;  // summed over time and dims, averaged over the batch of 2
    const TaeLossTerms terms = ComputeTaeLoss(target, prediction, mu, logvar, 7.0);
    const double reconstruction = HandNll(target, prediction, 272);
    const double root = HandNll(target, prediction, 8);
    EXPECT_NEAR(terms.reconstruction, reconstruction, 1e-4 * std::abs(reconstruction) + 1e-3);
    EXPECT_NEAR(terms.root, root, 1e-4 * std::abs(root) + 1e-3);
    EXPECT_NEAR(terms.kl, kl, 1e-4 * std::abs(kl) + 1e-4);
    EXPECT_NEAR(terms.total, reconstruction + 7.0 * root + kl, 1e-4 * std::abs(terms.total) + 1e-2);
  }
}

class TaeTrainerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dataset_ = new std::string(MakeSmallDataset(TempFolder("tae-data")));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dataset_);
    delete dataset_;
  }
  TaeTrainingOptions Options(const std::string& work) const {
    TaeTrainingOptions o;
    o.dataset = *dataset_;
    o.work = work;
    o.tae = TinyConfig().tae;
    o.iterations = 40;
    o.batch = 8;
    o.learning_rate = 2e-3;
    o.warmup = 2;
    o.seed = 7;
    o.threads = 1;  // one thread: steady timing on a loaded machine
    o.checkpoint_every = 1000;
    return o;
  }
  static std::string* dataset_;
};
std::string* TaeTrainerTest::dataset_ = nullptr;

double Mean(const std::vector<double>& v, size_t begin, size_t end) {
  double sum = 0.0;
  for (size_t i = begin; i < end; ++i) sum += v[i];
  return sum / static_cast<double>(end - begin);
}

// Rows [from, from + count) of the real clip as a float array.
FloatArray RealClipRows(int64_t from, int64_t count) {
  const FeatureMatrix clip = testing::LoadClip();
  std::vector<float> values;
  for (int64_t f = from; f < from + count; ++f) {
    for (int64_t d = 0; d < clip.cols(); ++d) values.push_back(static_cast<float>(clip(f, d)));
  }
  return FloatArray({count, clip.cols()}, std::move(values));
}

// The position and path terms' values against the codec's decoding of the same frames: the
// clip's global positions minus the pelvis, and the root's path; a window from frame k sees
// them turned by the clip's heading at k, so that its first frame is that frame's heading-free
// posture, and its path starts at frame k's root.
TEST(TaeTrainingTest, WindowPositionsAreTheCodecsAroundThePelvisInTheWindowsFirstFrame) {
  const FeatureMatrix clip = testing::LoadClip();
  const std::vector<SmplPose> poses = DecodeSequence(clip.topRows(400));
  for (const int64_t from : {0, 300}) {
    const FloatArray positions = PelvisRelativeWorldPositions(RealClipRows(from, 64));
    ASSERT_EQ(positions.shape, (std::vector<int64_t>{64, 22, 3}));
    const Eigen::Matrix3d turn = RotationY(HeadingAngle(poses[from].root_orientation));
    double worst = 0.0, spread = 0.0;
    for (int64_t t = 0; t < 64; ++t) {
      const SmplPose& pose = poses[from + t];
      for (int j = 0; j < kJointCount; ++j) {
        const Eigen::Vector3d expected = turn * (pose.positions[j] - pose.positions[0]);
        const float* got = &positions.values[(t * 22 + j) * 3];
        worst = std::max(worst, (expected - Eigen::Vector3d(got[0], got[1], got[2])).norm());
        spread = std::max(spread, expected.norm());
      }
    }
    EXPECT_LT(worst, 1e-4) << "window from frame " << from;
    EXPECT_GT(spread, 0.5) << "the body's extent, so that a wrong turn would show";
    // The root's ground path from the window's first frame, turned the same way.
    const FloatArray path = RootPathFromFirstFrame(RealClipRows(from, 64));
    ASSERT_EQ(path.shape, (std::vector<int64_t>{64, 2}));
    double path_worst = 0.0, travelled = 0.0;
    for (int64_t t = 0; t < 64; ++t) {
      const Eigen::Vector3d expected =
          turn * (poses[from + t].root_position - poses[from].root_position);
      const Eigen::Vector2d got(path.values[t * 2], path.values[t * 2 + 1]);
      path_worst = std::max(path_worst, (Eigen::Vector2d(expected.x(), expected.z()) - got).norm());
      travelled = std::max(travelled, got.norm());
    }
    EXPECT_LT(path_worst, 1e-4) << "window from frame " << from;
    EXPECT_GT(travelled, 0.1) << "the root moves, so that a wrong turn of its path would show";
  }
  // The first frame of the window from 300 is that frame's heading-free posture.
  const FloatArray window = PelvisRelativeWorldPositions(RealClipRows(300, 4));
  for (int j = 0; j < kJointCount; ++j) {
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(window.values[j * 3 + a], clip(300, 8 + 3 * j + a) - clip(300, 8 + a), 1e-5);
    }
  }
  EXPECT_THROW(PelvisRelativeWorldPositions(FloatArray({4, 70}, std::vector<float>(280))),
               std::invalid_argument);
  EXPECT_THROW(RootPathFromFirstFrame(FloatArray({0, 272}, {})), std::invalid_argument);
}

TEST_F(TaeTrainerTest, AFewDozenStepsLowerTheLossAndTheLatentsLoad) {
  const std::string work = TempFolder("tae-work");
  int reports = 0;
  const TrainingResult r = TrainTae(Options(work), [&](const TrainingProgress& p) {
    ++reports;
    EXPECT_EQ(p.stage, "tae");
    EXPECT_GT(p.iterations_per_second, 0.0);
    EXPECT_TRUE(p.losses.count("reconstruction") && p.losses.count("kl") && p.losses.count("root"));
  });
  ASSERT_EQ(r.loss_history.size(), 40u);
  EXPECT_EQ(reports, 1);  // log_every 50: only the final report
  EXPECT_LT(Mean(r.loss_history, 35, 40), 0.9 * Mean(r.loss_history, 0, 5))
      << "first " << r.loss_history.front() << ", last " << r.loss_history.back();
  EXPECT_TRUE(fs::exists(work + "/tae/weights.safetensors"));

  ExtractLatentsOptions extract;
  extract.dataset = *dataset_;
  extract.work = work;
  extract.tae = TinyConfig().tae;
  extract.threads = 1;
  extract.float16_encoder = false;  // compared below with the float32 checkpoint's model
  const int64_t encoded = ExtractLatents(extract);
  EXPECT_EQ(encoded, 40);
  const NpyArray end = ReadNpy(work + "/latents/end_latent.npy");
  EXPECT_EQ(end.shape, (std::vector<int64_t>{1, 8}));
  // The end latent is what the inference code computes from the same TAE: mu of 4 zero frames.
  ModelConfig config = TinyConfig();
  const std::string random = TempFolder("tae-random");
  WriteRandomModel(config, random, {});
  ModelFiles files = {work + "/latents/tae.safetensors", random + "/model.safetensors",
                      work + "/latents/mean.npy", work + "/latents/std.npy", ""};
  const auto model =
      MotionStreamer::Load(config, files, MakeTextEncoder({"hashing", ""}), {/*threads=*/1});
  const std::vector<float> expected = end.ToFloats();
  for (int i = 0; i < 8; ++i) EXPECT_NEAR(model->end_latent()[i], expected[i], 1e-5);
  fs::remove_all(random);
  fs::remove_all(work);
}

void ExpectError(const std::function<void()>& run, const std::string& needle) {
  try {
    run();
    ADD_FAILURE() << "no error; expected one mentioning '" << needle << "'";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST_F(TaeTrainerTest, ResumingGivesTheSameLossesAndWeightsAsOneRun) {
  const std::string straight = TempFolder("tae-straight"), parts = TempFolder("tae-parts");
  TaeTrainingOptions o = Options(straight);
  o.iterations = 12;
  const TrainingResult whole = TrainTae(o);
  o.work = parts;
  o.stop_at = 5;
  const TrainingResult first = TrainTae(o);
  EXPECT_EQ(first.iterations, 5);
  o.stop_at = 0;
  const TrainingResult second = TrainTae(o);
  EXPECT_EQ(second.resumed_from, 5);
  ASSERT_EQ(second.loss_history.size(), 7u);
  for (size_t i = 0; i < 5; ++i) EXPECT_EQ(first.loss_history[i], whole.loss_history[i]) << i;
  for (size_t i = 0; i < 7; ++i) EXPECT_EQ(second.loss_history[i], whole.loss_history[5 + i]) << i;
  const StateDict a = ReadSafetensors(straight + "/tae/weights.safetensors");
  const StateDict b = ReadSafetensors(parts + "/tae/weights.safetensors");
  ASSERT_EQ(a.size(), b.size());
  for (const auto& [name, tensor] : a) EXPECT_EQ(tensor.ToFloats(), b.at(name).ToFloats()) << name;
  // Other options are refused, naming the option.
  o.batch = 4;
  try {
    TrainTae(o);
    ADD_FAILURE() << "resumed with another batch size";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("batch"), std::string::npos) << e.what();
  }
  fs::remove_all(straight);
  fs::remove_all(parts);
}

// Real clips join the windows at their share, their training part only; they belong to the
// run's identity, and a share without clips (or clips without a share) is refused.
TEST_F(TaeTrainerTest, RealClipsJoinTheWindowsAtTheirShare) {
  const std::string plain = TempFolder("tae-plain"), mixed = TempFolder("tae-real");
  TaeTrainingOptions o = Options(plain);
  o.iterations = 6;
  const TrainingResult without = TrainTae(o);
  EXPECT_EQ(without.losses.count("real_windows"), 0u);
  o.work = mixed;
  o.real.clips = {std::string(KINEMA_SHARED_DIR) + "/data/clip_000000_272.npy"};
  o.real.share = 0.5;
  o.stop_at = 3;
  TrainTae(o);
  o.stop_at = 0;
  const TrainingResult with = TrainTae(o);
  EXPECT_EQ(with.resumed_from, 3);
  ASSERT_EQ(with.losses.count("real_windows"), 1u);
  EXPECT_GT(with.losses.at("real_windows"), 0);  // of 8 windows at a share of 0.5
  EXPECT_LT(with.losses.at("real_windows"), 8);
  EXPECT_NE(with.loss_history.back(), without.loss_history.back());

  TaeTrainingOptions other = o;
  other.real.share = 0.25;
  ExpectError([&] { TrainTae(other); }, "real_share");  // resuming with another share
  other.real = RealClipMix{};
  ExpectError([&] { TrainTae(other); }, "this run has it unset");  // resuming without the clips
  other = Options(TempFolder("tae-real-bad"));
  other.real.clips = o.real.clips;
  ExpectError([&] { TrainTae(other); }, "--real-clip files with a real share of 0");
  other.real.clips.clear();
  other.real.share = 0.3;
  ExpectError([&] { TrainTae(other); }, "a real share without --real-clip files");
  other.real.clips = o.real.clips;
  other.real.train_fraction = 0.05;  // 32 frames at 30 fps: less than the 64-frame window
  ExpectError([&] { TrainTae(other); }, "fewer than a window of 64");
  fs::remove_all(other.work);
  fs::remove_all(plain);
  fs::remove_all(mixed);
}

TEST_F(TaeTrainerTest, BadInputIsAClearError) {
  const std::string work = TempFolder("tae-bad");
  TaeTrainingOptions o = Options(work);
  o.dataset = work + "/no-such-dataset";
  ExpectError([&] { TrainTae(o); }, "no such data set folder");

  // A split file with a line that is not a clip id, and one naming a missing clip.
  const std::string copy = work + "/data";
  fs::copy(*dataset_, copy, fs::copy_options::recursive);
  std::ofstream(copy + "/train.txt") << "000001\nclip two\n";
  o.dataset = copy;
  ExpectError([&] { TrainTae(o); }, "train.txt:2: 'clip two' is not a clip id");
  std::ofstream(copy + "/train.txt") << "999999\n";
  ExpectError([&] { TrainTae(o); }, "no motion file");

  // A diverging run stops at the first non-finite loss, naming the iteration.
  o = Options(work + "/nan");
  o.learning_rate = 1e30;
  o.warmup = 0;
  ExpectError([&] { TrainTae(o); }, "loss is not finite");

  ExtractLatentsOptions extract;
  extract.dataset = *dataset_;
  extract.work = work + "/nothing";
  extract.tae = TinyConfig().tae;
  ExpectError([&] { ExtractLatents(extract); }, "no TAE checkpoint");
  fs::remove_all(work);
}

}  // namespace
}  // namespace kinema::model
