// The AR trainer on real LibTorch: the differentiable training model computes what the
// inference code computes on the same weights; a few dozen steps lower the diffusion loss;
// resuming is bit-identical; the trained model folder loads and generates; bad input is a clear
// error.
#include "model/training/ar_training.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "model/checkpoint/safetensors.h"
#include "model/random_model.h"
#include "model/sampling/noise.h"
#include "model/torch/motionstreamer.h"
#include "model/training/progress.h"
#include "model/training/tae_training.h"
#include "model/training/training_data.h"
#include "tests/model/training_fixture.h"

namespace kinema::model {
namespace {

namespace fs = std::filesystem;
using testing::MakeSmallDataset;
using testing::TempFolder;
using testing::TinyConfig;

FloatArray Random(std::vector<int64_t> shape, uint64_t seed, float scale) {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  std::vector<float> v(static_cast<size_t>(n));
  SeededNoise(seed).Normal(v.data(), static_cast<int>(n));
  for (float& x : v) x *= scale;
  return FloatArray(std::move(shape), std::move(v));
}

double MaxDifference(const FloatArray& a, const FloatArray& b) {
  EXPECT_EQ(a.shape, b.shape);
  double worst = 0.0;
  for (size_t i = 0; i < a.values.size() && i < b.values.size(); ++i)
    worst = std::max(worst, static_cast<double>(std::abs(a.values[i] - b.values[i])));
  return worst;
}

TEST(TrainableArTest, ComputesWhatTheInferenceCodeComputes) {
  ModelConfig config = TinyConfig();
  config.transformer.layers = 2;
  const std::string dir = TempFolder("ar-parity");
  const std::string yaml = WriteRandomModel(config, dir, {});
  const auto model = MotionStreamer::Load(LoadModelBundle(yaml), {/*threads=*/1});
  StateDict weights = ReadSafetensors(dir + "/model.safetensors");
  for (auto it = weights.begin(); it != weights.end();) {
    it = it->first.rfind("tae.", 0) == 0 ? weights.erase(it) : std::next(it);
  }
  // Latents of the TAE's scale (the random model's wte is 1000x smaller than its other layers).
  const FloatArray text = Random({2, 768}, 1, 0.04f);
  const FloatArray latents = Random({2, 7, 8}, 2, 300.0f);
  const FloatArray expected = model->TransformerForward(text, latents);
  const FloatArray got = TrainingTransformerForward(config, weights, text, latents);
  double scale = 0.0;
  for (float v : expected.values) scale = std::max(scale, static_cast<double>(std::abs(v)));
  EXPECT_LT(MaxDifference(expected, got), 1e-5 * std::max(1.0, scale));

  const FloatArray x = Random({5, 8}, 3, 1.0f);
  const FloatArray c = Random({5, 32}, 4, 1.0f);
  const std::vector<int64_t> t = {0, 7, 21, 33, 49};
  EXPECT_LT(
      MaxDifference(model->HeadForward(x, t, c), TrainingHeadForward(config, weights, x, t, c)),
      1e-5);
  fs::remove_all(dir);
}

// Runs the TAE stages once for the whole suite: the AR trainer reads their latents.
class ArTrainerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dataset_ = new std::string(MakeSmallDataset(TempFolder("ar-data")));
    work_ = new std::string(TempFolder("ar-work"));
    TaeTrainingOptions tae;
    tae.dataset = *dataset_;
    tae.work = *work_;
    tae.tae = TinyConfig().tae;
    tae.iterations = 10;
    tae.batch = 8;
    tae.learning_rate = 2e-3;
    tae.threads = 1;
    TrainTae(tae);
    ExtractLatentsOptions extract;
    extract.dataset = *dataset_;
    extract.work = *work_;
    extract.tae = TinyConfig().tae;
    extract.threads = 1;
    ExtractLatents(extract);
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dataset_);
    fs::remove_all(*work_);
    delete dataset_;
    delete work_;
  }
  // A work folder with the suite's latents and no AR checkpoint yet.
  static std::string FreshWork(const std::string& name) {
    const std::string work = TempFolder(name);
    fs::copy(*work_ + "/latents", work + "/latents", fs::copy_options::recursive);
    return work;
  }
  static ArTrainingOptions Options(const std::string& work) {
    ArTrainingOptions o;
    o.dataset = *dataset_;
    o.work = work;
    o.model = TinyConfig();
    o.iterations = 40;
    o.batch = 8;
    o.max_latents = 12;
    o.head_repeat = 2;
    o.learning_rate = 3e-3;
    o.warmup = 3;
    o.seed = 11;
    o.threads = 1;  // steady timing on a loaded machine
    o.checkpoint_every = 1000;
    return o;
  }
  // Expects the first step's loss to move monotonically with the weight, over one run for each of
  // the weights 1, 4 and 100, set by `weigh` on the options `options` gives for a fresh work
  // folder; the folders are appended to *works.
  template <typename MakeOptions, typename Weigh>
  static void ExpectFirstLossMovesWithWeight(const std::string& name, MakeOptions options,
                                             Weigh weigh, std::vector<std::string>* works) {
    std::vector<double> losses;
    for (double weight : {1.0, 4.0, 100.0}) {
      works->push_back(FreshWork(name + "-" + std::to_string(losses.size())));
      ArTrainingOptions o = options(works->back());
      o.stop_at = 1;
      weigh(&o, weight);
      losses.push_back(TrainAr(o).loss_history.at(0));
    }
    EXPECT_NE(losses[0], losses[1]);
    EXPECT_GT((losses[1] - losses[0]) * (losses[2] - losses[1]), 0.0)
        << losses[0] << " " << losses[1] << " " << losses[2];
  }
  // A work folder whose model folder an AR stage of 3 iterations wrote.
  static std::string BrieflyTrainedWork(const std::string& name) {
    const std::string work = FreshWork(name);
    ArTrainingOptions o = Options(work);
    o.iterations = 3;
    TrainAr(o);
    return work;
  }
  // Quick decoder tuning of WORK/model on the suite's data set and the real clip.
  static DecoderTuningOptions DecoderOptions(const std::string& work) {
    DecoderTuningOptions d;
    d.dataset = *dataset_;
    d.work = work;
    d.tae = TinyConfig().tae;
    d.real.clips = {std::string(KINEMA_SHARED_DIR) + "/data/clip_000000_272.npy"};
    d.real.share = 0.5;
    d.iterations = 30;
    d.batch = 8;
    d.learning_rate = 3e-3;
    d.warmup = 2;
    d.threads = 1;
    return d;
  }
  // Expects resuming with `options` to be refused with an error that names `option`.
  static void ExpectResumeRefused(const ArTrainingOptions& options, const std::string& option) {
    try {
      TrainAr(options);
      ADD_FAILURE() << "resumed a run with another " << option;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(option), std::string::npos) << e.what();
    }
  }
  static std::string* dataset_;
  static std::string* work_;
};
std::string* ArTrainerTest::dataset_ = nullptr;
std::string* ArTrainerTest::work_ = nullptr;

double Mean(const std::vector<double>& v, size_t begin, size_t end) {
  double sum = 0.0;
  for (size_t i = begin; i < end; ++i) sum += v[i];
  return sum / static_cast<double>(end - begin);
}

TEST_F(ArTrainerTest, AFewDozenStepsLowerTheLossAndTheModelLoadsAndGenerates) {
  const std::string work = FreshWork("ar-train");
  const TrainingResult r = TrainAr(Options(work));
  ASSERT_EQ(r.loss_history.size(), 40u);
  EXPECT_LT(Mean(r.loss_history, 30, 40), 0.85 * Mean(r.loss_history, 0, 10))
      << "first " << r.loss_history.front() << ", last " << r.loss_history.back();
  EXPECT_GT(r.losses.at("two_forward_share"), 0.0);  // the ramp is on by the end
  ASSERT_EQ(r.output, work + "/model/model.yaml");

  // Matrices are shipped in float16, vectors in float32.
  const StateDict shipped = ReadSafetensors(work + "/model/model.safetensors");
  EXPECT_EQ(shipped.at("out_proj.weight").dtype(), DType::kFloat16);
  EXPECT_EQ(shipped.at("out_proj.bias").dtype(), DType::kFloat32);
  const auto model = MotionStreamer::Load(LoadModelBundle(r.output), {/*threads=*/1});
  // The latents were encoded as the shipped float16 encoder encodes: the folder's end latent is
  // exactly the one that encoder computes (mu of 4 zero frames); the float32 checkpoint's
  // differs in the last digits.
  ModelBundle computed = LoadModelBundle(r.output);
  computed.files.end_latent.clear();
  const auto recomputed = MotionStreamer::Load(computed, {/*threads=*/1});
  const std::vector<float> stored = ReadNpy(work + "/model/end_latent.npy").ToFloats();
  ASSERT_EQ(recomputed->end_latent().size(), stored.size());
  for (size_t i = 0; i < stored.size(); ++i) {
    EXPECT_EQ(recomputed->end_latent()[i], stored[i]) << i;
  }
  // Its streams attend to the 12 latents it was trained on, and an appended prompt keeps the
  // 6 its context windows gave it.
  EXPECT_EQ(model->config().transformer.window_latents, 12);
  EXPECT_EQ(model->config().transformer.append_context_latents, 6);
  auto stream = model->NewStream(model->DefaultStreamOptions());
  stream->Start("a person walks forward");
  MotionChunk chunk;
  int latents = 0;
  StreamStatus status;
  while ((status = stream->Next(&chunk)) == StreamStatus::kLatent) {
    ++latents;
    ASSERT_EQ(chunk.frames.size(), 4u * 272u);
    for (float v : chunk.frames) ASSERT_TRUE(std::isfinite(v));
  }
  EXPECT_NE(status, StreamStatus::kFailed) << stream->error();
  EXPECT_LE(latents, 6);  // max_latents of the tiny config
  fs::remove_all(work);
}

TEST_F(ArTrainerTest, ResumingGivesTheSameLossesAndWeightsAsOneRun) {
  const std::string straight = FreshWork("ar-straight"), parts = FreshWork("ar-parts");
  ArTrainingOptions o = Options(straight);
  o.iterations = 10;
  const TrainingResult whole = TrainAr(o);
  o.work = parts;
  o.stop_at = 4;
  const TrainingResult first = TrainAr(o);
  EXPECT_EQ(first.output, parts + "/ar");  // not finished: no model folder yet
  EXPECT_FALSE(fs::exists(parts + "/model"));
  o.stop_at = 0;
  const TrainingResult second = TrainAr(o);
  EXPECT_EQ(second.resumed_from, 4);
  ASSERT_EQ(second.loss_history.size(), 6u);
  for (size_t i = 0; i < 6; ++i) EXPECT_EQ(second.loss_history[i], whole.loss_history[4 + i]) << i;
  const StateDict a = ReadSafetensors(straight + "/model/model.safetensors");
  const StateDict b = ReadSafetensors(parts + "/model/model.safetensors");
  ASSERT_EQ(a.size(), b.size());
  for (const auto& [name, tensor] : a) EXPECT_EQ(tensor.ToFloats(), b.at(name).ToFloats()) << name;
  fs::remove_all(straight);
  fs::remove_all(parts);
}

// A sizes file that sets the context an appended prompt keeps gets it in the trained model's
// config, in place of half a training window (on the default model 1 latent followed an appended
// text far better than 38: model/README.md, Training).
TEST_F(ArTrainerTest, TheSizesFilesAppendContextGoesIntoTheTrainedModel) {
  const std::string work = FreshWork("ar-append-context");
  ArTrainingOptions o = Options(work);
  o.iterations = 1;
  o.model.transformer.append_context_latents = 2;
  const TrainingResult r = TrainAr(o);
  const ModelConfig trained = LoadModelBundle(r.output).config;
  EXPECT_EQ(trained.transformer.append_context_latents, 2);
  EXPECT_EQ(trained.transformer.window_latents, 12);
  fs::remove_all(work);
}

// The end weight scales the loss of the end-latent targets alone: on the same batches and noise
// the first step's loss moves monotonically with it (a weighted mean of the same rows). It
// belongs to the run: resuming its checkpoint without it is refused, naming it.
TEST_F(ArTrainerTest, TheEndWeightWeighsTheEndLatentsLoss) {
  std::vector<std::string> works;
  const auto options = [](const std::string& work) {
    ArTrainingOptions o = Options(work);
    o.iterations = 3;
    return o;
  };
  ExpectFirstLossMovesWithWeight(
      "ar-end-weight", options, [](ArTrainingOptions* o, double w) { o->end_weight = w; }, &works);
  ArTrainingOptions resume = options(works[1]);  // end_weight left at 1
  ExpectResumeRefused(resume, "end_weight = 4.0");
  resume.end_weight = 0.0;
  EXPECT_THROW(TrainAr(resume), std::invalid_argument);
  for (const std::string& work : works) fs::remove_all(work);
}

// The switch weight scales the loss of the first targets after context latents alone (windows
// drawn from second segments with context here, so every batch has them): the first step's loss
// moves monotonically with it. A run with it is not resumed without it.
TEST_F(ArTrainerTest, TheSwitchWeightWeighsTheLatentsAfterTheContext) {
  std::vector<std::string> works;
  const auto options = [](const std::string& work) {
    ArTrainingOptions o = Options(work);
    o.iterations = 3;
    o.later_span_share = 1.0;
    o.context_share = 1.0;
    return o;
  };
  ExpectFirstLossMovesWithWeight(
      "ar-switch-weight", options, [](ArTrainingOptions* o, double w) { o->switch_weight = w; },
      &works);
  ArTrainingOptions resume = options(works[1]);  // switch_weight left at 1
  ExpectResumeRefused(resume, "switch_");
  resume.switch_weight = 4.0;
  resume.switch_latents = 0;
  EXPECT_THROW(TrainAr(resume), std::invalid_argument);
  for (const std::string& work : works) fs::remove_all(work);
}

TEST_F(ArTrainerTest, TuningTheDecoderLeavesTheEncoderAndItsLatentsAlone) {
  const std::string work = BrieflyTrainedWork("ar-decoder");
  const std::string file = work + "/model/model.safetensors";
  const StateDict before = ReadSafetensors(file);
  DecoderTuningOptions d = DecoderOptions(work);
  const TrainingResult r = TuneDecoder(d);
  ASSERT_EQ(r.loss_history.size(), 30u);
  EXPECT_LT(Mean(r.loss_history, 20, 30), Mean(r.loss_history, 0, 10));
  EXPECT_EQ(r.output, file);
  const StateDict after = ReadSafetensors(file);
  ASSERT_EQ(after.size(), before.size());
  int decoder_changed = 0;
  for (const auto& [name, tensor] : before) {
    const TensorData& now = after.at(name);
    EXPECT_EQ(now.dtype(), tensor.dtype()) << name;  // float16 matrices stay float16
    const bool decoder =
        name.rfind("tae.decoder.", 0) == 0 || name.rfind("tae.decode_proj.", 0) == 0;
    if (!decoder) {
      EXPECT_EQ(now.ToFloats(), tensor.ToFloats()) << name << " changed";
    } else if (now.ToFloats() != tensor.ToFloats()) {
      ++decoder_changed;
    }
  }
  EXPECT_GT(decoder_changed, 0);
  // The tuned model loads and streams.
  const auto model = MotionStreamer::Load(LoadModelBundle(work + "/model/model.yaml"), {1});
  auto stream = model->NewStream(model->DefaultStreamOptions());
  stream->Start("a person walks forward");
  MotionChunk chunk;
  EXPECT_NE(stream->Next(&chunk), StreamStatus::kFailed) << stream->error();

  // Bad input: no model to tune, a real share without real clips.
  DecoderTuningOptions bad = d;
  bad.work = TempFolder("ar-decoder-none");
  try {
    TuneDecoder(bad);
    ADD_FAILURE() << "tuned a model that does not exist";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("run kinema_train ar first"), std::string::npos)
        << e.what();
  }
  bad.real.clips.clear();
  EXPECT_THROW(TuneDecoder(bad), std::invalid_argument);
  bad = d;
  bad.encoder_anchor = -1.0;
  EXPECT_THROW(TuneDecoder(bad), std::invalid_argument);
  bad = d;
  bad.position_weight = -1.0;
  EXPECT_THROW(TuneDecoder(bad), std::invalid_argument);
  bad.position_weight = std::nan("");
  EXPECT_THROW(TuneDecoder(bad), std::invalid_argument);
  bad = d;
  bad.path_weight = -0.5;
  EXPECT_THROW(TuneDecoder(bad), std::invalid_argument);
  fs::remove_all(bad.work);
  fs::remove_all(work);
}

// The position and path terms join the loss: reported, finite, and falling with the rest;
// their weights are part of the run's identity in the checkpoint, so that no run without them
// resumes this one.
TEST_F(ArTrainerTest, ThePositionAndPathTermsTrainTheDecoderOnTheIntegratedHeading) {
  const std::string work = BrieflyTrainedWork("ar-positions");
  DecoderTuningOptions d = DecoderOptions(work);
  d.position_weight = 2.0;
  d.path_weight = 1.0;
  const TrainingResult r = TuneDecoder(d);
  for (const char* term : {"positions", "path"}) {
    ASSERT_TRUE(r.losses.count(term)) << term;
    EXPECT_TRUE(std::isfinite(r.losses.at(term))) << term;
  }
  ASSERT_EQ(r.loss_history.size(), 30u);
  EXPECT_LT(Mean(r.loss_history, 20, 30), Mean(r.loss_history, 0, 10));
  const std::string saved = work + "/decoder/state.json";
  ASSERT_TRUE(fs::exists(saved));
  std::ifstream state(saved);
  const std::string text((std::istreambuf_iterator<char>(state)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("position_weight"), std::string::npos) << text;
  EXPECT_NE(text.find("path_weight"), std::string::npos) << text;
  fs::remove_all(work);
}

// With an encoder anchor the encoder trains too: the harder it is held, the less its latents of
// the data set move; the end latent written beside the model is the tuned encoder's.
TEST_F(ArTrainerTest, AnAnchoredEncoderTrainsAndItsEndLatentIsWritten) {
  const std::string work = BrieflyTrainedWork("ar-anchor");
  const std::string before_model = work + "/model/model.yaml";
  const auto original = MotionStreamer::Load(LoadModelBundle(before_model), {1});
  TrainingSetOptions read;
  read.max_clips = 4;
  const TrainingSet data = ReadTrainingSet(*dataset_, read, TinyConfig().tae.frame_dim);
  std::vector<FloatArray> clips;
  for (const TrainingClip& clip : data.clips) clips.push_back(clip.frames);
  std::vector<double> moved;  // per anchor: the mean squared change of the clips' latents
  for (double anchor : {1e-4, 1e3}) {
    const std::string tuned = TempFolder("ar-anchor-" + std::to_string(moved.size()));
    fs::copy(work + "/model", tuned + "/model", fs::copy_options::recursive);
    DecoderTuningOptions d = DecoderOptions(tuned);
    d.real.augmentation.speeds = {0.9, 1.1};
    d.real.augmentation.posed_copies = 1;
    d.encoder_anchor = anchor;
    d.iterations = 20;
    const TrainingResult r = TuneDecoder(d);
    EXPECT_GT(r.losses.at("anchor"), 0.0);
    ASSERT_TRUE(r.losses.count("end_latent_shift"));
    const StateDict after = ReadSafetensors(tuned + "/model/model.safetensors");
    const StateDict before = ReadSafetensors(work + "/model/model.safetensors");
    int encoder_changed = 0;
    for (const auto& [name, tensor] : before) {
      if (name.rfind("tae.encoder.", 0) == 0 && after.at(name).ToFloats() != tensor.ToFloats()) {
        ++encoder_changed;
      }
    }
    EXPECT_GT(encoder_changed, 0);
    const auto model = MotionStreamer::Load(LoadModelBundle(tuned + "/model/model.yaml"), {1});
    const int per_latent = static_cast<int>(TinyConfig().tae.frames_per_latent());
    const FloatArray zeros({per_latent, TinyConfig().tae.frame_dim},
                           std::vector<float>(per_latent * TinyConfig().tae.frame_dim, 0.0f));
    const FloatArray end = model->Encode(zeros).mu;
    ASSERT_EQ(end.values.size(), model->end_latent().size());
    for (size_t i = 0; i < end.values.size(); ++i) {
      EXPECT_NEAR(model->end_latent()[i], end.values[i], 1e-5) << i;
    }
    double squares = 0.0, count = 0.0;
    for (const FloatArray& clip : clips) {
      const FloatArray now = model->Encode(clip).mu, was = original->Encode(clip).mu;
      for (size_t i = 0; i < now.values.size(); ++i) {
        squares += std::pow(now.values[i] - was.values[i], 2);
        count += 1.0;
      }
    }
    moved.push_back(squares / count);
    fs::remove_all(tuned);
  }
  EXPECT_LT(moved[1], 0.5 * moved[0]) << moved[0] << " " << moved[1];
  fs::remove_all(work);
}

TEST_F(ArTrainerTest, BadInputIsAClearError) {
  const std::string work = TempFolder("ar-bad");
  ArTrainingOptions o = Options(work);
  try {
    TrainAr(o);
    ADD_FAILURE() << "trained without latents";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("run kinema_train latents first"), std::string::npos)
        << e.what();
  }
  o.work = FreshWork("ar-bad-nan");
  o.learning_rate = 1e30;
  o.warmup = 0;
  try {
    TrainAr(o);
    ADD_FAILURE() << "a diverging run did not stop";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("loss is not finite"), std::string::npos) << e.what();
  }
  o.max_latents = 1000;
  EXPECT_THROW(TrainAr(o), std::invalid_argument);
  fs::remove_all(o.work);
  fs::remove_all(work);
}

}  // namespace
}  // namespace kinema::model
