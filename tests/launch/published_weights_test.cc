// launch/use_published_weights.sh on a release folder laid out as the published MotionStreamer
// release: the parity fixtures' checkpoints (real torch.save files in the published format, at
// small sizes) as Causal_TAE/net_last.pth and Experiments/t2m_model/latest.pth, the real
// statistics and end latent of ../shared/data, a sizes config made from the fixtures' manifest
// and a three-prompt embedding table or a small random sentence-T5 folder the test writes. The
// written config has absolute paths and the node's --check-model loads it; with the sentence-T5
// folder the node answers a typed prompt no table holds; a missing checkpoint and a table without
// the empty prompt fail with messages naming what is missing.
#include <gtest/gtest.h>
#include <signal.h>
#include <stdlib.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "model/random_model.h"
#include "model/text/random_sentence_t5.h"
#include "msgs/motion_command.h"
#include "msgs/smpl_frame.h"
#include "msgs/transport.h"
#include "tests/model/parity_fixture.h"
#include "tests/support/child_process.h"
#include "tests/support/generation_node_command.h"

namespace kinema {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

constexpr char kScript[] = KINEMA_SOURCE_DIR "/launch/use_published_weights.sh";

// A fake published release in a fresh temporary folder (symlinks to the real files), with the
// sizes config and the embedding table beside it, outside the release.
class LaunchPublishedWeightsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string pattern = (fs::temp_directory_path() / "kinema_published_XXXXXX").string();
    dir_ = mkdtemp(pattern.data());
    release_ = dir_ + "/release";
    const std::string data = std::string(KINEMA_SHARED_DIR) + "/data/";
    Link(model::parity::FixtureDir() + "/tae.pth", "Causal_TAE/net_last.pth");
    Link(model::parity::FixtureDir() + "/trans.pth", "Experiments/t2m_model/latest.pth");
    Link(data + "humanml3d_272_mean.npy", "humanml3d_272/mean_std/Mean.npy");
    Link(data + "humanml3d_272_std.npy", "humanml3d_272/mean_std/Std.npy");
    Link(data + "reference_end_latent.npy", "reference_end_latent_t2m_272.npy");

    // The fixtures' sizes with the published file layout, as the script's --config expects.
    model::ModelFiles files;
    files.tae_weights = "Causal_TAE/net_last.pth";
    files.transformer_weights = "Experiments/t2m_model/latest.pth";
    files.mean = "humanml3d_272/mean_std/Mean.npy";
    files.std = "humanml3d_272/mean_std/Std.npy";
    files.end_latent = "reference_end_latent_t2m_272.npy";
    std::ofstream(sizes()) << model::ModelConfigYaml(model::parity::ConfigFromManifest(), files,
                                                     {"table", "t5xxl_embeddings.json"});
  }
  void TearDown() override { fs::remove_all(dir_); }

  void Link(const std::string& target, const std::string& name) {
    ASSERT_TRUE(fs::exists(target)) << target;
    fs::create_directories(fs::path(release_ + "/" + name).parent_path());
    fs::create_symlink(target, release_ + "/" + name);
  }
  std::string sizes() const { return dir_ + "/fixture_sizes.yaml"; }

  // Writes a sentence-T5-XXL-sized table (768 values) for `prompts`; returns its path.
  std::string WriteTable(const std::vector<std::string>& prompts) const {
    const int dim = model::parity::ConfigFromManifest().transformer.text_dim;
    std::map<std::string, std::vector<float>> table;
    for (size_t p = 0; p < prompts.size(); ++p) {
      std::vector<float> v(dim);
      for (int i = 0; i < dim; ++i) v[i] = 0.03f * std::sin(0.1f * (i + 1) * (p + 1));
      table.emplace(prompts[p], std::move(v));
    }
    const std::string path = dir_ + "/t5xxl_embeddings.json";
    model::EmbeddingTable(std::move(table), dim, "test").Save(path);
    return path;
  }

  // Writes a small random sentence-T5 folder in float16 whose features fit the fixtures' model;
  // returns its path.
  std::string WriteSentenceT5() const {
    model::RandomSentenceT5Options options;
    options.encoder.vocab_size = 320;
    options.encoder.d_model = 32;
    options.encoder.d_kv = 8;
    options.encoder.num_heads = 4;
    options.encoder.d_ff = 64;
    options.encoder.num_layers = 2;
    options.dense_out = model::parity::ConfigFromManifest().transformer.text_dim;
    options.max_seq_length = 32;
    options.spiece_model =
        std::string(KINEMA_SHARED_DIR) + "/fixtures/sentence_t5/model/spiece.model";
    const std::string folder = dir_ + "/sentence-t5-small";
    model::WriteRandomSentenceT5(options, folder);
    return folder;
  }

  // Runs the script with `args`; returns its exit status, with its output in *log.
  int Run(const std::vector<std::string>& args, std::string* log) const {
    std::vector<std::string> argv = {"/bin/bash", kScript};
    argv.insert(argv.end(), args.begin(), args.end());
    testing::ChildProcess run(argv);
    const int status = run.Wait(120s);
    *log = run.stdout_text() + run.stderr_text();
    stdout_ = run.stdout_text();
    stderr_ = run.stderr_text();
    return status;
  }

  std::string dir_, release_;
  mutable std::string stdout_, stderr_;
};

const std::vector<std::string> kPrompts = {"", "a person stands still", "a person walks forward"};

TEST_F(LaunchPublishedWeightsTest, WritesAnAbsoluteConfigThatTheNodeLoads) {
  const std::string table = WriteTable(kPrompts);
  std::string log;
  ASSERT_EQ(Run({release_, table, "--config", sizes(), "--build-dir", KINEMA_BUILD_DIR}, &log), 0)
      << log;

  // The config: every file absolute, in the release, and the table given.
  const std::string out = release_ + "/kinema_model.yaml";
  std::ifstream in(out);
  ASSERT_TRUE(in) << out << "\n" << log;
  std::stringstream text;
  text << in.rdbuf();
  const model::ModelBundle bundle = model::ParseModelBundle(text.str(), out);
  const std::vector<std::pair<std::string, std::string>> expected = {
      {bundle.files.tae_weights, "Causal_TAE/net_last.pth"},
      {bundle.files.transformer_weights, "Experiments/t2m_model/latest.pth"},
      {bundle.files.mean, "humanml3d_272/mean_std/Mean.npy"},
      {bundle.files.std, "humanml3d_272/mean_std/Std.npy"},
      {bundle.files.end_latent, "reference_end_latent_t2m_272.npy"}};
  for (const auto& [path, name] : expected) {
    EXPECT_TRUE(fs::path(path).is_absolute()) << path;
    EXPECT_EQ(path, release_ + "/" + name);
  }
  EXPECT_EQ(bundle.text_encoder.kind, "table");
  EXPECT_EQ(bundle.text_encoder.path, table);
  EXPECT_EQ(bundle.config.tae.width, 64) << "the sizes of --config";
  EXPECT_EQ(bundle.config.head.width, 96);

  // The check's summary: sizes and the table's prompts.
  for (const std::string& line :
       {std::string("model: parity fixtures A (") + out + ")",
        std::string("tae: width 64, latent 16, 4 frames per latent"),
        std::string("transformer: 2 layers, 4 heads, embed dim 64, mlp hidden 256, block 78"),
        std::string("head: width 96, 3 blocks; sampler ddpm, 50 steps"),
        std::string("weights: transformer float32, head float32, head modulation float32"),
        std::string("parameters: "), std::string("test embedding table (3 prompts)"),
        std::string("prompts: 3; empty prompt \"\": present; idle prompt \"a person stands "
                    "still\": present"),
        std::string("ok: the generation node can serve this model"),
        // The commands printed last.
        std::string(KINEMA_SOURCE_DIR "/launch/run.sh"),
        std::string("--model ") + out + " \"a person walks forward\"",
        std::string("--model ") + out + " --preset ddpm25-bf16"}) {
    EXPECT_NE(stdout_.find(line), std::string::npos) << line << "\n" << log;
  }

  // --out puts the config elsewhere (folders created); the paths stay those of the release.
  const std::string other = dir_ + "/configs/published.yaml";
  ASSERT_EQ(
      Run({release_, table, "--config", sizes(), "--build-dir", KINEMA_BUILD_DIR, "--out", other},
          &log),
      0)
      << log;
  EXPECT_EQ(model::LoadModelBundle(other).files.tae_weights, release_ + "/Causal_TAE/net_last.pth");
}

// With a sentence-T5 folder the config names it, and the node answers a prompt typed at run
// time that no table holds.
TEST_F(LaunchPublishedWeightsTest, ASentenceT5FolderAnswersATypedPrompt) {
  const std::string st5 = WriteSentenceT5();
  const std::string cache = WriteTable(kPrompts);
  std::string log;
  ASSERT_EQ(
      Run({release_, st5, "--cache", cache, "--config", sizes(), "--build-dir", KINEMA_BUILD_DIR},
          &log),
      0)
      << log;
  const std::string out = release_ + "/kinema_model.yaml";
  const model::ModelBundle bundle = model::LoadModelBundle(out);
  EXPECT_EQ(bundle.text_encoder.kind, "sentence-t5");
  EXPECT_EQ(bundle.text_encoder.path, st5);
  EXPECT_EQ(bundle.text_encoder.cache, cache);
  for (const std::string& line :
       {std::string("text encoder: sentence-t5"), std::string("float16 weights"),
        std::string("with a cache of 3 prompts"), std::string("sentence-T5 encodes any prompt"),
        std::string("ok: the generation node can serve this model")}) {
    EXPECT_NE(stdout_.find(line), std::string::npos) << line << "\n" << log;
  }

  const std::string pub = "ipc://" + dir_ + "/pub";
  const std::string cmd = "ipc://" + dir_ + "/cmd";
  testing::ChildProcess node(testing::GenerationNodeCommand(
      KINEMA_BUILD_DIR "/nodes/kinema_generation", out, pub, cmd,
      {"--set", "generation.pacing=batch", "--set", "generation.on_motion_end=end"}));
  zmq::context_t context(1);
  msgs::Subscriber frames(context, {{pub}, {"motion/smpl", "generation/status"}});
  msgs::CommandClient client(context, cmd);
  std::optional<msgs::ReceivedMessage> first;
  for (int i = 0; i < 300 && !first; ++i) first = frames.Receive(100ms);
  ASSERT_TRUE(first) << "no status from the node: " << node.stderr_text();
  msgs::MotionCommand start;
  start.stream = "typed";
  start.action = msgs::CommandAction::kStart;
  start.text = "Somebody hops sideways twice, then bows deeply.";  // in no table
  start.max_duration = 1.0;
  start.seed = 3;
  std::optional<msgs::CommandReply> reply;
  for (int attempt = 0; attempt < 100 && !reply; ++attempt) {
    if (auto bytes = client.Request(msgs::Encode(start), 200ms))
      reply = msgs::DecodeCommandReply(*bytes);
  }
  ASSERT_TRUE(reply) << node.stderr_text();
  ASSERT_TRUE(reply->accepted) << reply->reason;
  int received = 0;
  bool ended = false;
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  while (!ended && std::chrono::steady_clock::now() < deadline) {
    auto message = frames.Receive(100ms);
    if (!message || message->topic != "motion/smpl") continue;
    const msgs::SmplFrame frame = msgs::DecodeSmplFrame(message->body);
    if (frame.stream != "typed") continue;
    ++received;
    ended = frame.end_of_stream;
  }
  EXPECT_TRUE(ended) << received << " frames\n" << node.stderr_text();
  EXPECT_GT(received, 0);
  EXPECT_LE(received, 32) << "1 s of motion: 8 latents of 4 frames";
  ::kill(node.pid(), SIGTERM);
  EXPECT_EQ(node.Wait(30s), 0) << node.stderr_text();
}

TEST_F(LaunchPublishedWeightsTest, AMissingCheckpointFailsNamingIt) {
  const std::string table = WriteTable(kPrompts);
  fs::remove(release_ + "/Experiments/t2m_model/latest.pth");
  std::string log;
  EXPECT_EQ(Run({release_, table, "--config", sizes(), "--build-dir", KINEMA_BUILD_DIR}, &log), 1)
      << log;
  EXPECT_NE(stderr_.find("missing " + release_ + "/Experiments/t2m_model/latest.pth"),
            std::string::npos)
      << log;
  EXPECT_NE(stderr_.find("transformer weights"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(release_ + "/kinema_model.yaml")) << "nothing written";
}

TEST_F(LaunchPublishedWeightsTest, ATableWithoutTheEmptyPromptFailsSayingSo) {
  const std::string table = WriteTable({"a person stands still", "a person walks forward"});
  std::string log;
  EXPECT_EQ(Run({release_, table, "--config", sizes(), "--build-dir", KINEMA_BUILD_DIR}, &log), 1)
      << log;
  EXPECT_NE(stderr_.find("the empty prompt '' (the unconditional branch of classifier-free "
                         "guidance) cannot be encoded"),
            std::string::npos)
      << log;
  EXPECT_NE(stderr_.find(table), std::string::npos) << "names the table\n" << log;
}

TEST_F(LaunchPublishedWeightsTest, BadCommandLinesExitTwo) {
  std::string log;
  EXPECT_EQ(Run({release_}, &log), 2) << log;
  EXPECT_NE(stderr_.find("expected RELEASE_DIR and ST5_DIR"), std::string::npos) << log;
  EXPECT_EQ(Run({release_, WriteTable(kPrompts), "--fast"}, &log), 2) << log;
  EXPECT_NE(stderr_.find("unknown option '--fast'"), std::string::npos) << log;
  EXPECT_EQ(Run({release_, dir_ + "/none.json"}, &log), 1) << log;
  EXPECT_NE(stderr_.find("none.json does not exist"), std::string::npos) << log;
  EXPECT_EQ(Run({release_, dir_}, &log), 1) << log;  // a folder that is no sentence-T5 model
  EXPECT_NE(stderr_.find("not a sentence-transformers folder"), std::string::npos) << log;
}

}  // namespace
}  // namespace kinema
