// MotionGenerator::NextBatch on a real (tiny, random-weight) MotionStreamer: a batch of streams
// in every situation Next() meets (just started, advanced, continuing a context, after a prompt
// change, without guidance, other temperature, at its latent limit, ending, sliding its window,
// failing on NaN, with a few-step sampler) gives what Next() gives each of them alone, up to float
// rounding; a batch with one sampling stream is Next() exactly; bad batches are refused before any
// stream changes.
#include "model/motion_generator.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <string>

#include "model/random_model.h"
#include "model/torch/motionstreamer.h"
#include "tests/model/training_fixture.h"
#include "tests/support/poisoned_noise.h"

namespace kinema::model {
namespace {

const std::vector<std::string> kPrompts = {"a person walks forward", "a person waves"};

std::unique_ptr<MotionStreamer> LoadTinyModel() {
  const std::string dir = "/tmp/kinema-next-batch-test-" + std::to_string(::getpid());
  RandomModelOptions options;
  options.prompts = kPrompts;
  options.feature_std = 0.5f;
  const std::string path = WriteRandomModel(testing::TinyConfig(), dir, options);
  auto model = MotionStreamer::Load(LoadModelBundle(path), {2});
  std::filesystem::remove_all(dir);
  return model;
}

const MotionStreamer& Model() {
  static const std::unique_ptr<MotionStreamer> model = LoadTinyModel();
  return *model;
}

// How to make a stream and bring it to its position before the batched rounds.
struct Spec {
  std::string name;
  std::function<void(StreamOptions*)> options;  // changes to BaseOptions(); empty: none
  std::function<void(MotionStream&)> prepare;
  int poison = 0;  // the NaN draw of a PoisonedNoise; 0: the default SeededNoise
};

StreamOptions BaseOptions(uint64_t seed) {
  StreamOptions o = Model().DefaultStreamOptions();
  o.end_threshold = 0;  // random weights never come near the end latent anyway
  o.max_latents = 0;
  o.seed = seed;
  return o;
}

void Advance(MotionStream& stream, int latents) {
  MotionChunk chunk;
  for (int i = 0; i < latents; ++i) ASSERT_EQ(stream.Next(&chunk), StreamStatus::kLatent);
}

std::vector<Spec> Specs() {
  const int steps = Model().config().diffusion.sampling_steps;
  const int latent_dim = Model().config().tae.latent_dim;
  const int window = Model().config().transformer.block_size - 1;
  std::vector<float> context(static_cast<size_t>(5) * latent_dim);
  for (size_t i = 0; i < context.size(); ++i) context[i] = 0.3f * std::sin(0.7f * i);
  return {
      {"just started", {}, [](MotionStream& s) { s.Start(kPrompts[0]); }},
      {"advanced",
       {},
       [](MotionStream& s) {
         s.Start(kPrompts[0]);
         Advance(s, 3);
       }},
      {"from a context",
       {},
       [context](MotionStream& s) {
         s.Start(kPrompts[1], context);
         Advance(s, 1);
       }},
      {"appended",
       {},
       [](MotionStream& s) {
         s.Start(kPrompts[0]);
         Advance(s, 2);
         s.Append(kPrompts[1]);
       }},
      {"cfg 1", [](StreamOptions* o) { o->cfg_scale = 1.0f; },
       [](MotionStream& s) {
         s.Start(kPrompts[1]);
         Advance(s, 1);
       }},
      {"cfg 2.5, temperature 0.5, traced",
       [](StreamOptions* o) {
         o->cfg_scale = 2.5f;
         o->temperature = 0.5f;
         o->record_trace = true;
       },
       [](MotionStream& s) {
         s.Start(kPrompts[0]);
         Advance(s, 2);
       }},
      {"limit in round 2", [](StreamOptions* o) { o->max_latents = 2; },
       [](MotionStream& s) {
         s.Start(kPrompts[0]);
         Advance(s, 1);
       }},
      {"ends in round 1",
       [](StreamOptions* o) { o->end_threshold = std::numeric_limits<float>::max(); },
       [](MotionStream& s) { s.Start(kPrompts[1]); }},
      {"sliding window",
       {},
       [window](MotionStream& s) {
         s.Start(kPrompts[1]);
         Advance(s, window - 1);  // the window fills in round 1 and slides from round 2
       }},
      {"NaN in round 2",
       {},
       [](MotionStream& s) {
         s.Start(kPrompts[0]);
         Advance(s, 1);
       },
       // 1 + steps draws per latent: the warm-up latent, round 1, then mid-way through round 2.
       2 * (1 + steps) + 5},
      // Few-step samplers: each group of streams with the same sampler is one batched loop.
      {"dpm-solver++, 5 steps, traced",
       [](StreamOptions* o) {
         o->sampler = SamplingMethod::kDpmSolver;
         o->sampling_steps = 5;
         o->record_trace = true;
       },
       [](MotionStream& s) {
         s.Start(kPrompts[1]);
         Advance(s, 1);
       }},
      {"ddim, 5 steps",
       [](StreamOptions* o) {
         o->sampler = SamplingMethod::kDdim;
         o->sampling_steps = 5;
       },
       [](MotionStream& s) { s.Start(kPrompts[0]); }},
      {"dpm-solver++, 5 steps, no guidance",
       [](StreamOptions* o) {
         o->sampler = SamplingMethod::kDpmSolver;
         o->sampling_steps = 5;
         o->cfg_scale = 1.0f;
       },
       [](MotionStream& s) { s.Start(kPrompts[0]); }},
  };
}

std::unique_ptr<MotionStream> Make(const Spec& spec, uint64_t seed) {
  StreamOptions options = BaseOptions(seed);
  if (spec.options) spec.options(&options);
  std::unique_ptr<NoiseSource> noise;
  if (spec.poison > 0) noise = std::make_unique<testing::PoisonedNoise>(seed, spec.poison);
  std::unique_ptr<MotionStream> stream = Model().NewStream(options, std::move(noise));
  spec.prepare(*stream);
  return stream;
}

// Within `relative` of the largest magnitude of `want` (at least 1). A random-weight model's
// DDPM loop magnifies float rounding (its first steps scale eps by up to sqrt(1/alpha_bar)), so
// values are compared at the scale of the whole vector, not element by element; a wrong draw
// or a mixed-up row would be off by far more.
void ExpectNear(const std::vector<float>& got, const std::vector<float>& want,
                const std::string& what, float relative = 1e-4f) {
  ASSERT_EQ(got.size(), want.size()) << what;
  float scale = 1.0f;
  for (float v : want) scale = std::max(scale, std::abs(v));
  for (size_t i = 0; i < got.size(); ++i) {
    ASSERT_NEAR(got[i], want[i], relative * scale) << what << " [" << i << "]";
  }
}

void ExpectSameChunk(const MotionChunk& got, const MotionChunk& want, const std::string& what) {
  EXPECT_EQ(got.index, want.index) << what;
  ExpectNear(got.latent, want.latent, what + ": latent");
  ExpectNear(got.frames, want.frames, what + ": frames");
  ExpectNear(got.conditions, want.conditions, what + ": conditions");
  EXPECT_NEAR(got.end_distance, want.end_distance, 1e-4f * std::max(1.0f, want.end_distance))
      << what;
  ExpectNear(got.trace.x, want.trace.x, what + ": trace x");
  ExpectNear(got.trace.eps, want.trace.eps, what + ": trace eps");
  ExpectNear(got.trace.sample, want.trace.sample, what + ": trace sample");
}

TEST(MotionGeneratorTest, NextBatchGivesWhatNextGivesEachStream) {
  const std::vector<Spec> specs = Specs();
  std::vector<std::unique_ptr<MotionStream>> batched, alone;
  for (size_t i = 0; i < specs.size(); ++i) {
    batched.push_back(Make(specs[i], 100 + i));
    alone.push_back(Make(specs[i], 100 + i));
  }
  std::vector<MotionChunk> batch_chunks(specs.size()), alone_chunks(specs.size());
  std::vector<MotionStream*> streams;
  std::vector<MotionChunk*> chunks;
  for (size_t i = 0; i < specs.size(); ++i) {
    streams.push_back(batched[i].get());
    chunks.push_back(&batch_chunks[i]);
  }
  std::vector<StreamStatus> expected_round2(specs.size(), StreamStatus::kLatent);
  expected_round2[6] = StreamStatus::kLimitReached;
  expected_round2[7] = StreamStatus::kEnded;
  expected_round2[9] = StreamStatus::kFailed;

  for (int round = 1; round <= 4; ++round) {
    // Caches released between rounds (as the generation node does when idle) are rebuilt.
    if (round == 3) Model().ReleaseCaches();
    std::vector<StreamStatus> statuses;
    Model().NextBatch(streams, chunks, &statuses);
    ASSERT_EQ(statuses.size(), specs.size());
    for (size_t i = 0; i < specs.size(); ++i) {
      const std::string what =
          "round " + std::to_string(round) + ", stream '" + specs[i].name + "'";
      const StreamStatus want = alone[i]->Next(&alone_chunks[i]);
      ASSERT_EQ(statuses[i], want) << what;
      if (round >= 2) {
        EXPECT_EQ(statuses[i], expected_round2[i]) << what;
      }
      EXPECT_EQ(batched[i]->latents_generated(), alone[i]->latents_generated()) << what;
      EXPECT_EQ(batched[i]->error(), alone[i]->error()) << what;
      if (want == StreamStatus::kLatent || (want == StreamStatus::kEnded && round == 1)) {
        ExpectSameChunk(batch_chunks[i], alone_chunks[i], what);
      }
    }
  }
  EXPECT_EQ(batch_chunks[7].frames.size(), 0u) << "the end latent is not part of the motion";
  // The traced stream's first step, before any magnification: the same x_T (the same draws),
  // and the batched head's eps within float rounding of the single stream's.
  const int n = Model().config().tae.latent_dim;
  const SamplerTrace& got = batch_chunks[5].trace;
  const SamplerTrace& want = alone_chunks[5].trace;
  ASSERT_GE(got.x.size(), static_cast<size_t>(n));
  EXPECT_EQ(std::vector<float>(got.x.begin(), got.x.begin() + n),
            std::vector<float>(want.x.begin(), want.x.begin() + n));
  ExpectNear(std::vector<float>(got.eps.begin(), got.eps.begin() + n),
             std::vector<float>(want.eps.begin(), want.eps.begin() + n), "first-step eps", 1e-5f);
  EXPECT_NE(batched[9]->error().find("not finite"), std::string::npos) << batched[9]->error();
  EXPECT_EQ(batch_chunks[10].trace.x.size(), static_cast<size_t>(5 * n)) << "5 steps traced";

  // Prompt changes after the limit and the end: the motion goes on, batched as before.
  batched[6]->Append(kPrompts[1]);
  alone[6]->Append(kPrompts[1]);
  batched[7]->Append(kPrompts[0]);
  alone[7]->Append(kPrompts[0]);
  std::vector<StreamStatus> statuses;
  Model().NextBatch(streams, chunks, &statuses);
  for (const size_t i : {size_t{6}, size_t{7}}) {
    ASSERT_EQ(statuses[i], alone[i]->Next(&alone_chunks[i])) << specs[i].name;
    ExpectSameChunk(batch_chunks[i], alone_chunks[i], specs[i].name + " after Append");
  }
}

TEST(MotionGeneratorTest, ABatchWithOneSamplingStreamIsExactlyNext) {
  StreamOptions limited = BaseOptions(5);
  limited.max_latents = 1;
  std::unique_ptr<MotionStream> a = Model().NewStream(limited);
  std::unique_ptr<MotionStream> b = Model().NewStream(BaseOptions(6));
  std::unique_ptr<MotionStream> reference = Model().NewStream(BaseOptions(6));
  a->Start(kPrompts[0]);
  Advance(*a, 1);  // at its limit: only b samples
  b->Start(kPrompts[1]);
  reference->Start(kPrompts[1]);
  MotionChunk ca, cb, cr;
  std::vector<StreamStatus> statuses;
  for (int round = 0; round < 3; ++round) {
    Model().NextBatch({a.get(), b.get()}, {&ca, &cb}, &statuses);
    ASSERT_EQ(statuses,
              (std::vector<StreamStatus>{StreamStatus::kLimitReached, StreamStatus::kLatent}));
    ASSERT_EQ(reference->Next(&cr), StreamStatus::kLatent);
    EXPECT_EQ(cb.latent, cr.latent) << "round " << round;
    EXPECT_EQ(cb.frames, cr.frames) << "round " << round;
  }
  Model().NextBatch({}, {}, &statuses);
  EXPECT_TRUE(statuses.empty());
}

// Forwards to the real model, keeping MotionGenerator's default NextBatch.
class Forwarding final : public MotionGenerator {
 public:
  explicit Forwarding(const MotionGenerator& inner) : inner_(inner) {}
  const ModelConfig& config() const override { return inner_.config(); }
  StreamOptions DefaultStreamOptions() const override { return inner_.DefaultStreamOptions(); }
  std::unique_ptr<MotionStream> NewStream(const StreamOptions& options,
                                          std::unique_ptr<NoiseSource> noise) const override {
    return inner_.NewStream(options, std::move(noise));
  }

 private:
  const MotionGenerator& inner_;
};

TEST(MotionGeneratorTest, TheDefaultNextBatchCallsNextOnEachStream) {
  const Forwarding generator(Model());
  std::unique_ptr<MotionStream> a = generator.NewStream(BaseOptions(1), nullptr);
  std::unique_ptr<MotionStream> b = generator.NewStream(BaseOptions(2), nullptr);
  std::unique_ptr<MotionStream> ra = Model().NewStream(BaseOptions(1));
  std::unique_ptr<MotionStream> rb = Model().NewStream(BaseOptions(2));
  for (MotionStream* s : {a.get(), b.get(), ra.get(), rb.get()}) s->Start(kPrompts[0]);
  MotionChunk ca, cb, cra, crb;
  std::vector<StreamStatus> statuses;
  generator.NextBatch({a.get(), b.get()}, {&ca, &cb}, &statuses);
  ASSERT_EQ(statuses, std::vector<StreamStatus>(2, StreamStatus::kLatent));
  ASSERT_EQ(ra->Next(&cra), StreamStatus::kLatent);
  ASSERT_EQ(rb->Next(&crb), StreamStatus::kLatent);
  EXPECT_EQ(ca.latent, cra.latent);
  EXPECT_EQ(cb.frames, crb.frames);
  EXPECT_THROW(generator.NextBatch({a.get()}, {}, &statuses), std::invalid_argument);
}

template <typename E>
void ExpectRefused(const std::function<void()>& fn, const std::string& needle) {
  try {
    fn();
    ADD_FAILURE() << "accepted; expected an error mentioning '" << needle << "'";
  } catch (const E& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(MotionGeneratorTest, BadBatchesAreRefusedBeforeAnyStreamChanges) {
  const std::unique_ptr<MotionStreamer> other = LoadTinyModel();  // same weights, another model
  std::unique_ptr<MotionStream> mine = Model().NewStream(BaseOptions(3));
  std::unique_ptr<MotionStream> reference = Model().NewStream(BaseOptions(3));
  std::unique_ptr<MotionStream> foreign = other->NewStream(BaseOptions(4));
  std::unique_ptr<MotionStream> unstarted = Model().NewStream(BaseOptions(5));
  mine->Start(kPrompts[0]);
  reference->Start(kPrompts[0]);
  foreign->Start(kPrompts[0]);
  MotionChunk c1, c2;
  std::vector<StreamStatus> statuses;
  const auto batch = [&](std::vector<MotionStream*> s, std::vector<MotionChunk*> c) {
    return [&statuses, s, c] { Model().NextBatch(s, c, &statuses); };
  };
  ExpectRefused<std::invalid_argument>(batch({mine.get(), foreign.get()}, {&c1, &c2}),
                                       "stream 1 was not made by this generator");
  ExpectRefused<std::invalid_argument>(batch({mine.get(), mine.get()}, {&c1, &c2}),
                                       "stream 1 appears twice");
  ExpectRefused<std::invalid_argument>(batch({mine.get()}, {&c1, &c2}), "1 streams but 2 chunks");
  ExpectRefused<std::invalid_argument>(batch({mine.get(), nullptr}, {&c1, &c2}),
                                       "entry 1 has a null stream");
  ExpectRefused<std::logic_error>(batch({mine.get(), unstarted.get()}, {&c1, &c2}),
                                  "stream 1 was never started");
  // None of these touched `mine`: it continues exactly as its twin.
  EXPECT_EQ(mine->latents_generated(), 0);
  ASSERT_EQ(mine->Next(&c1), StreamStatus::kLatent);
  ASSERT_EQ(reference->Next(&c2), StreamStatus::kLatent);
  EXPECT_EQ(c1.latent, c2.latent);
}

}  // namespace
}  // namespace kinema::model
