// launch/use_published_weights.sh on a release folder laid out as the published MotionStreamer
// release: the parity fixtures' checkpoints (real torch.save files in the published format, at
// small sizes) as Causal_TAE/net_last.pth and Experiments/t2m_model/latest.pth, the real
// statistics and end latent of ../shared/data, a sizes config made from the fixtures' manifest
// and a three-prompt embedding table the test writes. The written config has absolute paths and
// the node's --check-model loads it; a missing checkpoint and a table without the empty prompt
// fail with messages naming what is missing.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "model/random_model.h"
#include "tests/model/parity_fixture.h"
#include "tests/support/child_process.h"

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
  EXPECT_NE(stderr_.find("expected RELEASE_DIR and EMBEDDINGS_JSON"), std::string::npos) << log;
  EXPECT_EQ(Run({release_, WriteTable(kPrompts), "--fast"}, &log), 2) << log;
  EXPECT_NE(stderr_.find("unknown option '--fast'"), std::string::npos) << log;
  EXPECT_EQ(Run({release_, dir_ + "/none.json"}, &log), 1) << log;
  EXPECT_NE(stderr_.find("none.json does not exist"), std::string::npos) << log;
}

}  // namespace
}  // namespace kinema
