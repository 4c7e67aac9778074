// Whole sampling runs against the reference (fixture group "d. Full sampling"): for every run
// the manifest records, a stream replays the recorded noise and must reproduce the sampled
// latents, the decoded motion, the transformer conditions, the distances to the end latent,
// the early stop, and every DDPM step of every latent (the traces).
#include <memory>

#include "tests/model/parity_fixture.h"

namespace kinema::model {
namespace {

using parity::ExpectClose;
using parity::FixtureModel;

struct RunResult {
  std::vector<MotionChunk> emitted;  // kLatent chunks
  std::vector<MotionChunk> sampled;  // every sampled latent, the end latent included
  StreamStatus final_status = StreamStatus::kLatent;
  int64_t noise_calls = 0;
};

RunResult Replay(const std::string& run_name, const nlohmann::json& run) {
  const MotionStreamer& model = FixtureModel();
  StreamOptions options;
  options.cfg_scale = run.at("cfg").get<float>();
  options.temperature = run.at("temperature").get<float>();
  options.end_threshold = run.at("threshold").get<float>();
  options.max_latents = run.at("length").get<int>() / model.config().tae.frames_per_latent();
  options.record_trace = true;
  // Every recorded draw is (rows, latent_dim); only row 0 is used by the reference.
  std::vector<int64_t> offsets;
  for (const auto& draw : run.at("noise_order"))
    offsets.push_back(draw.at("offset").get<int64_t>());
  auto noise = std::make_unique<ReplayNoise>(parity::Floats(run_name + "_noise_draws"), offsets);
  ReplayNoise* replay = noise.get();
  std::unique_ptr<MotionStream> stream = model.NewStream(options, std::move(noise));
  stream->Start(run.at("tokenizer_calls").at(0).get<std::string>());
  RunResult result;
  while (true) {
    MotionChunk chunk;
    result.final_status = stream->Next(&chunk);
    if (result.final_status == StreamStatus::kLatent ||
        result.final_status == StreamStatus::kEnded) {
      result.sampled.push_back(chunk);
    }
    if (result.final_status != StreamStatus::kLatent) break;
    result.emitted.push_back(std::move(chunk));
  }
  result.noise_calls = replay->calls();
  return result;
}

// Concatenates one field of every chunk.
template <typename F>
std::vector<float> Gather(const std::vector<MotionChunk>& chunks, F field) {
  std::vector<float> out;
  for (const MotionChunk& c : chunks) {
    const std::vector<float>& v = field(c);
    out.insert(out.end(), v.begin(), v.end());
  }
  return out;
}

// Row 0 of a reference trace [n, steps, 2, latent]: what our trace [n][steps, latent] holds.
std::vector<float> RowZero(const std::vector<float>& trace, size_t latent) {
  std::vector<float> out;
  for (size_t i = 0; i < trace.size(); i += 2 * latent) {
    out.insert(out.end(), trace.begin() + i, trace.begin() + i + latent);
  }
  return out;
}

TEST(SamplingParityTest, EveryRecordedRunReplays) {
  const MotionStreamer& model = FixtureModel();
  const size_t latent = static_cast<size_t>(model.config().tae.latent_dim);
  const auto& runs = parity::Manifest().at("runs");
  ASSERT_FALSE(runs.empty());
  for (const auto& [name, run] : runs.items()) {
    SCOPED_TRACE("run " + name);
    const RunResult r = Replay(name, run);
    const size_t returned = run.at("n_tokens_returned").get<size_t>();
    const size_t sampled = run.at("n_tokens_sampled").get<size_t>();
    ASSERT_EQ(r.emitted.size(), returned);
    ASSERT_EQ(r.sampled.size(), sampled);
    EXPECT_EQ(r.final_status,
              sampled > returned ? StreamStatus::kEnded : StreamStatus::kLimitReached);
    EXPECT_EQ(r.noise_calls, static_cast<int64_t>(run.at("noise_order").size()));

    constexpr double kTol = parity::kSamplingTolerance;
    const std::vector<float> latents = Gather(
        r.emitted, [](const MotionChunk& c) -> auto& { return c.latent; });
    ExpectClose(name + "_latents", latents, parity::Floats(name + "_latents"), kTol);
    // The motion: the reference decodes the returned latents at once; the stream decoded them
    // one by one and de-normalised them.
    const FloatArray ref_motion = parity::Tensor(name + "_motion", true);
    const FloatArray whole = model.Decode(
        FloatArray({static_cast<int64_t>(returned), static_cast<int64_t>(latent)}, latents));
    ExpectClose(name + "_motion (Decode)", whole.values, ref_motion.values, kTol);
    const std::vector<float> frames = Gather(
        r.emitted, [](const MotionChunk& c) -> auto& { return c.frames; });
    ExpectClose(name + "_motion (stream, de-normalised)", frames,
                model.Denormalize(ref_motion).values, kTol);

    ExpectClose(name + "_mix_conditions",
                Gather(
                    r.sampled, [](const MotionChunk& c) -> auto& { return c.conditions; }),
                parity::Floats(name + "_mix_conditions"), kTol);
    std::vector<float> distances;
    for (const MotionChunk& c : r.sampled) distances.push_back(c.end_distance);
    ExpectClose(name + "_distances", distances, parity::Floats(name + "_distances"), kTol);
    ExpectClose(name + "_trace_x",
                Gather(
                    r.sampled, [](const MotionChunk& c) -> auto& { return c.trace.x; }),
                RowZero(parity::Floats(name + "_trace_x"), latent), kTol);
    ExpectClose(name + "_trace_eps",
                Gather(
                    r.sampled, [](const MotionChunk& c) -> auto& { return c.trace.eps; }),
                RowZero(parity::Floats(name + "_trace_eps"), latent), kTol);
    ExpectClose(name + "_trace_sample",
                Gather(
                    r.sampled, [](const MotionChunk& c) -> auto& { return c.trace.sample; }),
                RowZero(parity::Floats(name + "_trace_sample"), latent), kTol);
  }
}

}  // namespace
}  // namespace kinema::model
