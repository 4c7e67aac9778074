// The generation service's stream semantics on a real (small, random-weight) MotionStreamer:
// start/append/stop, continuity across a prompt change, the end-of-motion policies, streams
// past the block size, concurrent streams, pacing, and bad commands.
#include "model/generation/generation_service.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <filesystem>
#include <limits>
#include <map>
#include <mutex>
#include <thread>

#include "model/motion/motion_codec.h"
#include "model/motion/smpl_frame_conversion.h"
#include "model/random_model.h"
#include "model/text/hashing_text_encoder.h"
#include "model/torch/motionstreamer.h"
#include "msgs/limits.h"
#include "msgs/motion_command.h"
#include "msgs/smpl_kinematics.h"
#include "tests/support/poisoned_noise.h"

namespace kinema::model {
namespace {

using Clock = std::chrono::steady_clock;
using msgs::CommandAction;
using msgs::MotionCommand;
using msgs::SmplFrame;

const std::vector<std::string> kPrompts = {"a person walks forward", "a person waves",
                                           "a person stands still"};

ModelConfig SmallConfig() {
  ModelConfig c;
  c.name = "test-small";
  c.tae.width = 32;
  c.transformer.layers = 2;
  c.transformer.heads = 4;
  c.transformer.embed_dim = 64;
  c.transformer.mlp_hidden = 128;
  c.head.width = 64;
  c.head.blocks = 2;
  c.diffusion.train_steps = c.diffusion.sampling_steps = 10;
  c.sampling.end_threshold = 0;  // random weights never reach the end latent
  return c;
}

// One model for the whole binary: written once to a temporary folder.
const MotionStreamer& Model() {
  static const std::unique_ptr<MotionStreamer> model = [] {
    const std::string dir = "/tmp/kinema-generation-test-" + std::to_string(::getpid());
    RandomModelOptions options;
    options.prompts = kPrompts;
    options.feature_std = 0.001f;
    const std::string path = WriteRandomModel(SmallConfig(), dir, options);
    auto loaded = MotionStreamer::Load(LoadModelBundle(path), {2});
    std::filesystem::remove_all(dir);
    return loaded;
  }();
  return *model;
}

GenerationSettings BatchSettings() {
  GenerationSettings s;
  s.pacing = Pacing::kBatch;
  s.on_motion_end = OnMotionEnd::kEnd;
  return s;
}

MotionCommand Command(const std::string& stream, CommandAction action,
                      const std::string& text = "") {
  MotionCommand c;
  c.stream = stream;
  c.action = action;
  c.text = text;
  return c;
}

MotionCommand Start(const std::string& stream, const std::string& text, uint64_t seed) {
  MotionCommand c = Command(stream, CommandAction::kStart, text);
  c.seed = seed;
  return c;
}

// Collects what PumpFrames publishes, per stream.
struct Collector {
  std::map<std::string, std::vector<SmplFrame>> frames;
  GenerationService::FrameSink Sink() {
    return [this](SmplFrame& f) { frames[f.stream].push_back(f); };
  }
};

// Pumps until `done()` or the timeout; returns whether done.
bool PumpUntil(GenerationService& service, Collector& collector, const std::function<bool()>& done,
               std::chrono::seconds timeout = std::chrono::seconds(60)) {
  const auto deadline = Clock::now() + timeout;
  while (!done()) {
    if (Clock::now() > deadline) return false;
    service.PumpFrames(Clock::now(), collector.Sink());
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

// Numbered from 0 without gaps; only the last one flagged end_of_stream, if `ended`.
void ExpectConsecutive(const std::vector<SmplFrame>& frames, bool ended = true, float fps = 30) {
  for (size_t i = 0; i < frames.size(); ++i) {
    ASSERT_EQ(frames[i].frame, i) << "frames are numbered from 0 without gaps";
    EXPECT_EQ(frames[i].end_of_stream, ended && i + 1 == frames.size()) << "frame " << i;
    EXPECT_FLOAT_EQ(frames[i].fps, fps);
  }
}

// The frame rate of real-time tests that run several streams at once, with capacity_margin 1: a
// latent lasts 0.8 s, so that the real-time capacity admits them even on a machine so loaded
// that a round of the small model takes a hundred times its few milliseconds.
constexpr float kSlowFps = 5;

TEST(GenerationServiceTest, StartAppendStopGivesOneContinuousStream) {
  GenerationService service(Model(), Model().text_encoder(), BatchSettings());
  Collector c;
  ASSERT_TRUE(service.HandleCommand(Start("s", kPrompts[0], 1)).accepted);
  auto& frames = c.frames["s"];
  ASSERT_TRUE(PumpUntil(service, c, [&] { return frames.size() >= 40; }));
  const msgs::CommandReply appended =
      service.HandleCommand(Command("s", CommandAction::kAppend, kPrompts[1]));
  ASSERT_TRUE(appended.accepted) << appended.reason;
  ASSERT_TRUE(PumpUntil(service, c, [&] { return frames.back().segment == 1; }));
  ASSERT_TRUE(PumpUntil(service, c, [&] { return frames.size() >= 100; }));
  ASSERT_TRUE(service.HandleCommand(Command("s", CommandAction::kStop)).accepted);
  ASSERT_TRUE(PumpUntil(service, c, [&] { return frames.back().end_of_stream; }));
  EXPECT_FALSE(service.HasStream("s"));
  ExpectConsecutive(frames);

  // The segment switches once, from 0 to 1, at a latent boundary.
  size_t switch_at = 0;
  for (size_t i = 1; i < frames.size(); ++i) {
    ASSERT_GE(frames[i].segment, frames[i - 1].segment);
    if (frames[i].segment != frames[i - 1].segment) {
      EXPECT_EQ(switch_at, 0u) << "a second switch at " << i;
      switch_at = i;
    }
  }
  ASSERT_GT(switch_at, 0u);
  EXPECT_EQ(switch_at % 4, 0u);
  // Continuity: the stream is exactly what one MotionStream gives with the prompt changed at
  // that latent, decoded by one codec decoder that never restarts (so position, heading and
  // pose carry across the switch).
  const int64_t switch_latent = static_cast<int64_t>(switch_at) / 4;
  StreamOptions options = Model().DefaultStreamOptions();
  options.seed = 1;
  std::unique_ptr<MotionStream> reference = Model().NewStream(options);
  reference->Start(kPrompts[0]);
  StreamingDecoder decoder(DecoderConfig{NeutralSkeleton(), false});
  MotionChunk chunk;
  std::vector<SmplPose> poses;
  double lift = 0.0;  // the neutral skeleton stands where frame 0's decoded body stood
  for (size_t latent = 0; 4 * latent + 4 < frames.size(); ++latent) {
    if (static_cast<int64_t>(latent) == switch_latent) reference->Append(kPrompts[1]);
    ASSERT_EQ(reference->Next(&chunk), StreamStatus::kLatent);
    FeatureMatrix features(4, kFeatureDim);
    for (int i = 0; i < 4 * kFeatureDim; ++i) features.data()[i] = chunk.frames[i];
    decoder.DecodeChunk(features, &poses);
    for (int i = 0; i < 4; ++i) {
      if (latent == 0 && i == 0) lift = NeutralSkeletonLift(poses[0]);
      poses[i].root_position.y() += lift;
      SmplFrame expected;
      PoseToSmplFrame(poses[i], &expected);
      const SmplFrame& got = frames[4 * latent + i];
      ASSERT_EQ(got.joint_positions, expected.joint_positions) << "frame " << 4 * latent + i;
      ASSERT_EQ(got.local_rotations, expected.local_rotations) << "frame " << 4 * latent + i;
      // pos is the neutral skeleton posed by the frame's root and rotations, not the model's
      // position channels.
      ASSERT_EQ(got.joint_positions,
                msgs::SmplForwardKinematics(got.root_translation, got.root_orientation,
                                            got.local_rotations))
          << "frame " << 4 * latent + i;
      for (int k = 0; k < 3; ++k) ASSERT_EQ(got.joint_positions[k], got.root_translation[k]);
    }
  }
  // The frame after stop is the last: the stop took effect within the buffered frames.
  EXPECT_LE(frames.size(), 100u + BatchSettings().buffer_frames + 4);

  // Nothing further for the stopped stream.
  const size_t total = frames.size();
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  service.PumpFrames(Clock::now(), c.Sink());
  EXPECT_EQ(frames.size(), total);
  const GenerationCounters counters = service.counters();
  EXPECT_EQ(counters.streams_active, 0u);
  EXPECT_EQ(counters.frames_published, total);
  EXPECT_EQ(counters.commands_accepted, 3u);
}

// Frames of the same motion: equal (tolerance 0), or close. Batched streams differ by float
// rounding (the kernels sum a tile of 1-5 rows in 2 or 4 interleaved partial sums and a larger
// tile in one, so a row's last bits depend on how many rows share its call), and each sampled
// latent feeds the next, so on this random-weight model the difference grows along the motion:
// about 1e-6 in the first latent's frames, up to ~2e-3 by the ninth. A leak between streams
// would be of the order of the values themselves.
void ExpectSameMotion(const std::vector<SmplFrame>& a, const std::vector<SmplFrame>& b,
                      float tolerance, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  float largest = 0, first_latent = 0;  // differences: all frames, the first 4
  for (size_t i = 0; i < a.size(); ++i) {
    if (tolerance == 0) {
      ASSERT_EQ(a[i].joint_positions, b[i].joint_positions) << what << ", frame " << i;
      ASSERT_EQ(a[i].local_rotations, b[i].local_rotations) << what << ", frame " << i;
      continue;
    }
    for (size_t j = 0; j < a[i].joint_positions.size(); ++j) {
      largest = std::max(largest, std::abs(a[i].joint_positions[j] - b[i].joint_positions[j]));
    }
    for (size_t j = 0; j < a[i].local_rotations.size(); ++j) {
      largest = std::max(largest, std::abs(a[i].local_rotations[j] - b[i].local_rotations[j]));
    }
    if (i < 4) first_latent = largest;
  }
  EXPECT_LE(first_latent, tolerance / 20) << what << ": the first latent's frames";
  EXPECT_LE(largest, tolerance) << what << ": all " << a.size() << " frames";
}

TEST(GenerationServiceTest, ConcurrentStreamsAreIndependent) {
  // Two streams with the same prompt and seed, interleaved on one generation thread with a
  // third, give identical motion: no state leaks between streams. Served one at a time they
  // are equal bit for bit; batched (their rows at different places of the head's GEMMs), equal
  // up to float rounding.
  for (const int max_batch : {1, 8}) {
    GenerationSettings settings = BatchSettings();
    settings.max_batch = max_batch;
    GenerationService service(Model(), Model().text_encoder(), settings);
    Collector c;
    for (const std::string id : {"a", "b"}) {
      MotionCommand start = Start(id, kPrompts[0], 7);
      start.max_duration = 1.2f;  // 9 latents, 36 frames
      ASSERT_TRUE(service.HandleCommand(start).accepted);
    }
    ASSERT_TRUE(service.HandleCommand(Start("other", kPrompts[1], 8)).accepted);
    ASSERT_TRUE(PumpUntil(service, c, [&] {
      return !c.frames["a"].empty() && c.frames["a"].back().end_of_stream &&
             !c.frames["b"].empty() && c.frames["b"].back().end_of_stream;
    }));
    const auto& a = c.frames["a"];
    ASSERT_EQ(a.size(), 36u);
    ExpectConsecutive(a);
    ExpectSameMotion(a, c.frames["b"], max_batch == 1 ? 0.0f : 5e-3f,
                     "max_batch " + std::to_string(max_batch));
    EXPECT_TRUE(service.HasStream("other")) << "still going";
    EXPECT_FALSE(c.frames["other"].empty());
  }
}

TEST(GenerationServiceTest, BatchedStreamsGiveTheMotionOfStreamsServedOneAtATime) {
  // Four streams (one without guidance, one starting later, one with an append) served in
  // batches of up to 4 give the frames they give one latent at a time (max_batch 1), up to
  // float rounding (see ExpectSameMotion); the counters agree.
  std::map<int, Collector> runs;
  std::map<int, GenerationCounters> counters;
  for (const int max_batch : {1, 4}) {
    GenerationSettings settings = BatchSettings();
    settings.max_batch = max_batch;
    GenerationService service(Model(), Model().text_encoder(), settings);
    Collector& c = runs[max_batch];
    for (int i = 0; i < 3; ++i) {
      MotionCommand start = Start("s" + std::to_string(i), kPrompts[i % 2], 20 + i);
      start.max_duration = 1.2f;  // 9 latents, 36 frames
      if (i == 1) start.guidance_scale = 1.0f;
      ASSERT_TRUE(service.HandleCommand(start).accepted);
    }
    ASSERT_TRUE(PumpUntil(service, c, [&] { return c.frames["s0"].size() >= 8; }));
    MotionCommand late = Start("s3", kPrompts[1], 23);
    late.max_duration = 1.2f;
    ASSERT_TRUE(service.HandleCommand(late).accepted);
    MotionCommand append = Command("s2", CommandAction::kAppend, kPrompts[0]);
    append.max_duration = 0.4f;  // 3 more latents
    ASSERT_TRUE(service.HandleCommand(append).accepted);
    ASSERT_TRUE(PumpUntil(service, c, [&] {
      for (int i = 0; i < 4; ++i) {
        const auto& f = c.frames["s" + std::to_string(i)];
        if (f.empty() || !f.back().end_of_stream) return false;
      }
      return true;
    }));
    counters[max_batch] = service.counters();
  }
  for (int i = 0; i < 4; ++i) {
    const std::string id = "s" + std::to_string(i);
    const auto& batched = runs[4].frames[id];
    const auto& alone = runs[1].frames[id];
    ExpectConsecutive(batched);
    // (When the append takes effect depends on timing, which differs between the runs: s2 is
    // compared up to its second segment.)
    if (id != "s2") {
      ASSERT_EQ(batched.size(), 36u) << id;
      ASSERT_EQ(alone.size(), 36u) << id;
    }
    size_t common = 0;
    while (common < std::min(batched.size(), alone.size()) && batched[common].segment == 0 &&
           alone[common].segment == 0) {
      ++common;
    }
    ExpectSameMotion(std::vector<SmplFrame>(batched.begin(), batched.begin() + common),
                     std::vector<SmplFrame>(alone.begin(), alone.begin() + common), 5e-3f, id);
  }
  for (const int max_batch : {1, 4}) {
    const GenerationCounters& n = counters[max_batch];
    EXPECT_EQ(n.latents * 4, n.frames_published) << "max_batch " << max_batch;
    EXPECT_EQ(n.frames_published, 3 * 36 + runs[max_batch].frames["s2"].size())
        << "max_batch " << max_batch;
    EXPECT_EQ(n.streams_failed, 0u) << "max_batch " << max_batch;
  }
}

TEST(GenerationServiceTest, MotionEndEitherEndsTheStreamOrContinuesWithTheIdlePrompt) {
  {
    GenerationService service(Model(), Model().text_encoder(), BatchSettings());
    Collector c;
    MotionCommand start = Start("s", kPrompts[0], 2);
    start.max_duration = 0.4f;  // 3 latents
    ASSERT_TRUE(service.HandleCommand(start).accepted);
    ASSERT_TRUE(PumpUntil(
        service, c, [&] { return !c.frames["s"].empty() && c.frames["s"].back().end_of_stream; }));
    EXPECT_EQ(c.frames["s"].size(), 12u);
    ExpectConsecutive(c.frames["s"]);
    const msgs::CommandReply late =
        service.HandleCommand(Command("s", CommandAction::kAppend, kPrompts[1]));
    EXPECT_FALSE(late.accepted);
  }
  GenerationSettings idle = BatchSettings();
  idle.on_motion_end = OnMotionEnd::kIdle;
  idle.idle_prompt = kPrompts[2];
  GenerationService service(Model(), Model().text_encoder(), idle);
  Collector c;
  MotionCommand start = Start("s", kPrompts[0], 2);
  start.max_duration = 0.4f;
  ASSERT_TRUE(service.HandleCommand(start).accepted);
  ASSERT_TRUE(PumpUntil(service, c, [&] { return c.frames["s"].size() >= 40; }));
  const auto& frames = c.frames["s"];
  EXPECT_EQ(frames[11].segment, 0u);
  EXPECT_EQ(frames[12].segment, 1u) << "the idle prompt continues the motion";
  EXPECT_FALSE(frames.back().end_of_stream);
  // An append after the idle took over is a normal prompt change.
  ASSERT_TRUE(service.HandleCommand(Command("s", CommandAction::kAppend, kPrompts[1])).accepted);
  ASSERT_TRUE(PumpUntil(service, c, [&] { return c.frames["s"].back().segment == 2; }));
  EXPECT_TRUE(service.HasStream("s"));
}

TEST(GenerationServiceTest, AStreamLongerThanTheBlockSizeKeepsGoing) {
  GenerationService service(Model(), Model().text_encoder(), BatchSettings());
  Collector c;
  MotionCommand start = Start("long", kPrompts[0], 3);
  const int block = Model().config().transformer.block_size;  // 1 text token + 77 latents
  start.max_duration = static_cast<float>((block + 10) * 4 / 30.0);
  ASSERT_TRUE(service.HandleCommand(start).accepted);
  ASSERT_TRUE(PumpUntil(service, c, [&] {
    return !c.frames["long"].empty() && c.frames["long"].back().end_of_stream;
  }));
  EXPECT_EQ(c.frames["long"].size(), static_cast<size_t>(4 * (block + 10)));
  ExpectConsecutive(c.frames["long"]);
  EXPECT_EQ(service.counters().streams_failed, 0u);
}

TEST(GenerationServiceTest, RealTimePacingSpacesFramesAtTheirTimestamps) {
  GenerationSettings settings;
  settings.on_motion_end = OnMotionEnd::kEnd;
  GenerationService service(Model(), Model().text_encoder(), settings);
  Collector c;
  MotionCommand start = Start("rt", kPrompts[0], 4);
  start.max_duration = 0.8f;  // 6 latents, 24 frames: 0.77 s from the first to the last
  ASSERT_TRUE(service.HandleCommand(start).accepted);
  std::vector<Clock::time_point> arrival;
  const auto deadline = Clock::now() + std::chrono::seconds(30);
  while ((c.frames["rt"].empty() || !c.frames["rt"].back().end_of_stream) &&
         Clock::now() < deadline) {
    const Clock::time_point next = service.PumpFrames(Clock::now(), c.Sink());
    while (arrival.size() < c.frames["rt"].size()) arrival.push_back(Clock::now());
    std::this_thread::sleep_until(std::min(next, Clock::now() + std::chrono::milliseconds(2)));
  }
  const auto& frames = c.frames["rt"];
  ASSERT_EQ(frames.size(), 24u);
  ExpectConsecutive(frames);
  // Not one burst: the last frame comes no earlier than 23 periods after the first.
  EXPECT_GE(arrival.back() - arrival.front(), std::chrono::milliseconds(23 * 1000 / 30));
  // Nominal wall-clock times are 1/30 s apart unless an underrun re-anchored the schedule.
  if (service.counters().underruns == 0 && service.counters().late_publishes == 0) {
    for (size_t i = 1; i < frames.size(); ++i) {
      EXPECT_NEAR(frames[i].t_wall_ns - frames[i - 1].t_wall_ns, 1e9 / 30, 2) << i;
    }
  }
  for (size_t i = 1; i < frames.size(); ++i)
    EXPECT_GE(frames[i].t_mono_ns, frames[i - 1].t_mono_ns);
}

TEST(GenerationServiceTest, ALeadPublishesFramesThatFarAheadOfTheirTimestamps) {
  GenerationSettings settings;
  settings.on_motion_end = OnMotionEnd::kEnd;
  settings.publish_lead_frames = 6;
  GenerationService service(Model(), Model().text_encoder(), settings);
  Collector c;
  MotionCommand start = Start("lead", kPrompts[0], 4);
  start.max_duration = 0.8f;  // 24 frames
  ASSERT_TRUE(service.HandleCommand(start).accepted);
  // Frames 0..7 (two latents) are made before the first pump: the schedule starts at the first
  // publish, so the burst below measures the lead alone, not how fast a loaded machine makes
  // the second latent.
  const auto deadline = Clock::now() + std::chrono::seconds(30);
  while (service.counters().latents < 2 && Clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_GE(service.counters().latents, 2u);
  std::vector<Clock::time_point> arrival;
  while ((c.frames["lead"].empty() || !c.frames["lead"].back().end_of_stream) &&
         Clock::now() < deadline) {
    const Clock::time_point next = service.PumpFrames(Clock::now(), c.Sink());
    while (arrival.size() < c.frames["lead"].size()) arrival.push_back(Clock::now());
    std::this_thread::sleep_until(std::min(next, Clock::now() + std::chrono::milliseconds(2)));
  }
  const auto& frames = c.frames["lead"];
  ASSERT_EQ(frames.size(), 24u);
  ExpectConsecutive(frames);
  ASSERT_EQ(service.counters().underruns, 0u);
  // Frames 1..6 go out with frame 0 (all made already), frame 7 one period after it; the
  // stream is still paced, 6 frames early: the last comes 17 periods after the first, not 23.
  // The bounds allow half a period: frame 0's arrival is taken after the pump that published
  // it, a few ms late on a loaded machine, and half a period still tells a lead of 6 from one
  // of 5 or 7.
  const auto half_period = std::chrono::microseconds(1'000'000 / 60);
  EXPECT_LT(arrival[6] - arrival[0], 2 * half_period);
  EXPECT_GE(arrival[7] - arrival[0], half_period);
  EXPECT_GE(arrival.back() - arrival.front(), 33 * half_period);
  EXPECT_LT(arrival.back() - arrival.front(), 45 * half_period);
  // The timestamps stay the nominal ones, 1/30 s apart from the first frame's.
  if (service.counters().late_publishes == 0) {
    for (size_t i = 1; i < frames.size(); ++i) {
      EXPECT_NEAR(frames[i].t_wall_ns - frames[i - 1].t_wall_ns, 1e9 / 30, 2) << i;
    }
  }
}

TEST(GenerationServiceTest, AFrameReadyInTimeButPublishedLateIsALatePublishNotAnUnderrun) {
  GenerationService service(Model(), Model().text_encoder(), GenerationSettings{});
  Collector c;
  ASSERT_TRUE(service.HandleCommand(Start("late", kPrompts[0], 5)).accepted);
  ASSERT_TRUE(PumpUntil(service, c, [&] { return !c.frames["late"].empty(); }));
  // The publisher stalls for far longer than a frame period while the generation thread fills
  // the buffer (the test model makes a latent in milliseconds): the next frame was ready.
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const size_t before = c.frames["late"].size();
  service.PumpFrames(Clock::now(), c.Sink());
  EXPECT_EQ(c.frames["late"].size(), before + 1) << "one frame due: the schedule re-anchors on it";
  EXPECT_EQ(service.counters().late_publishes, 1u);
  EXPECT_EQ(service.counters().underruns, 0u);
}

TEST(GenerationServiceTest, BadCommandsAreRejectedWithAReasonAndStreamsGoOn) {
  GenerationSettings settings = BatchSettings();
  settings.max_streams = 2;
  GenerationService service(Model(), Model().text_encoder(), settings);
  Collector c;
  ASSERT_TRUE(service.HandleCommand(Start("run", kPrompts[0], 5)).accepted);
  ASSERT_TRUE(PumpUntil(service, c, [&] { return c.frames["run"].size() >= 8; }));

  const auto expect_rejected = [&](const msgs::CommandReply& reply, const std::string& needle) {
    EXPECT_FALSE(reply.accepted) << needle;
    EXPECT_NE(reply.reason.find(needle), std::string::npos) << reply.reason;
  };
  expect_rejected(service.HandleCommand(std::string_view("\x93\x01\x02")), "malformed command");
  expect_rejected(service.HandleCommand(Command("nope", CommandAction::kAppend, kPrompts[1])),
                  "no such stream");
  expect_rejected(service.HandleCommand(Command("nope", CommandAction::kStop)), "no such stream");
  // The wire's limits hold for a command built in code too (msgs::CheckMotionCommand).
  expect_rejected(service.HandleCommand(Start("x", std::string(msgs::kMaxPromptBytes + 1, 'a'), 1)),
                  "motion_command.text: expected a prompt of at most 1024 bytes, found 1025");
  expect_rejected(service.HandleCommand(Start("x", "   ", 1)), "only white space");
  expect_rejected(service.HandleCommand(Start("bad id", kPrompts[0], 1)),
                  "not allowed in a stream id");
  expect_rejected(service.HandleCommand(Start("x", "a person does a backflip", 1)),
                  "'a person does a backflip'");
  MotionCommand guidance = Start("x", kPrompts[0], 1);
  guidance.guidance_scale = 50;
  expect_rejected(service.HandleCommand(guidance), "motion_command.guidance");
  MotionCommand steps = Start("x", kPrompts[0], 1);
  steps.sampling_steps = 900;
  expect_rejected(service.HandleCommand(steps), "has 10 diffusion steps");
  MotionCommand sampler = Start("x", kPrompts[0], 1);
  sampler.sampler = "euler";
  expect_rejected(service.HandleCommand(sampler), "unknown sampler 'euler'");
  MotionCommand embedding = Start("x", kPrompts[0], 1);
  embedding.embedding = std::vector<float>(10, 0.1f);
  expect_rejected(service.HandleCommand(embedding), "has 768");
  MotionCommand duration = Start("x", kPrompts[0], 1);
  duration.max_duration = 1e6f;
  expect_rejected(service.HandleCommand(duration), "motion_command.max_duration");
  MotionCommand seeded_append = Command("run", CommandAction::kAppend, kPrompts[1]);
  seeded_append.seed = 3;
  expect_rejected(service.HandleCommand(seeded_append), "at start");
  ASSERT_TRUE(service.HandleCommand(Start("second", kPrompts[1], 6)).accepted);
  expect_rejected(service.HandleCommand(Start("third", kPrompts[1], 6)), "at capacity: 2 streams");

  // A precomputed embedding of the right size is accepted instead of the text.
  MotionCommand with_feature = Start("second", "anything", 6);
  with_feature.embedding = std::vector<float>(768, 0.03f);
  EXPECT_TRUE(service.HandleCommand(with_feature).accepted) << "replaces 'second'";
  // A few-step sampler is chosen per stream at start; an append may not change it.
  MotionCommand few_steps = Start("second", kPrompts[1], 6);
  few_steps.sampler = "dpm-solver++";
  few_steps.sampling_steps = 4;
  EXPECT_TRUE(service.HandleCommand(few_steps).accepted) << "replaces 'second' again";
  MotionCommand same = Command("second", CommandAction::kAppend, kPrompts[0]);
  same.sampler = "dpm-solver++";
  same.sampling_steps = 4;
  EXPECT_TRUE(service.HandleCommand(same).accepted) << "repeats the stream's sampler";
  MotionCommand changed = Command("second", CommandAction::kAppend, kPrompts[0]);
  changed.sampling_steps = 5;
  expect_rejected(service.HandleCommand(changed), "set per stream, at start");
  ASSERT_TRUE(PumpUntil(service, c, [&] { return c.frames["second"].size() >= 8; }))
      << "the few-step stream publishes frames";

  // The running stream was not disturbed.
  const size_t before = c.frames["run"].size();
  ASSERT_TRUE(PumpUntil(service, c, [&] { return c.frames["run"].size() >= before + 8; }));
  ExpectConsecutive(c.frames["run"], /*ended=*/false);
  const GenerationCounters counters = service.counters();
  EXPECT_EQ(counters.commands_rejected, 15u);
  EXPECT_EQ(counters.commands_malformed, 1u);
  EXPECT_NE(service.errors().at("command").find("set per stream"), std::string::npos);
}

// The real model, every call passed on (its streams are the real model's, so NextBatch batches
// them): the test generators below change one thing each.
class DelegatingGenerator : public MotionGenerator {
 public:
  explicit DelegatingGenerator(const MotionGenerator& inner) : inner_(inner) {}
  const ModelConfig& config() const override { return inner_.config(); }
  StreamOptions DefaultStreamOptions() const override { return inner_.DefaultStreamOptions(); }
  std::unique_ptr<MotionStream> NewStream(const StreamOptions& options,
                                          std::unique_ptr<NoiseSource> noise) const override {
    return inner_.NewStream(options, std::move(noise));
  }
  void NextBatch(const std::vector<MotionStream*>& streams, const std::vector<MotionChunk*>& chunks,
                 std::vector<StreamStatus>* statuses) const override {
    inner_.NextBatch(streams, chunks, statuses);
  }
  void ReleaseCaches() const override { inner_.ReleaseCaches(); }

 protected:
  const MotionGenerator& inner_;
};

// The real model, with NaN injected into the noise of the streams of seed 666 at draw `poison`
// (1-based): the real code path by which a stream's sampling fails.
class PoisonedGenerator final : public DelegatingGenerator {
 public:
  PoisonedGenerator(const MotionGenerator& inner, int poison)
      : DelegatingGenerator(inner), poison_(poison) {}
  std::unique_ptr<MotionStream> NewStream(const StreamOptions& options,
                                          std::unique_ptr<NoiseSource> noise) const override {
    if (options.seed == 666)
      noise = std::make_unique<testing::PoisonedNoise>(options.seed, poison_);
    return inner_.NewStream(options, std::move(noise));
  }

 private:
  const int poison_;
};

// NaN injected into one stream's noise: that stream ends (its last frame flagged), the error is
// kept, and another stream is unaffected.
TEST(GenerationServiceTest, NanInGenerationEndsThatStreamWithAnError) {
  const PoisonedGenerator generator(Model(), 3 * 11 + 1);
  GenerationService service(generator, Model().text_encoder(), BatchSettings());
  Collector c;
  ASSERT_TRUE(service.HandleCommand(Start("bad", kPrompts[0], 666)).accepted);
  ASSERT_TRUE(service.HandleCommand(Start("good", kPrompts[0], 1)).accepted);
  ASSERT_TRUE(PumpUntil(service, c, [&] {
    return !c.frames["bad"].empty() && c.frames["bad"].back().end_of_stream &&
           c.frames["good"].size() >= 40;
  }));
  // Each latent draws 1 + (1 + steps) values: the poisoned draw is in the fourth latent.
  EXPECT_EQ(c.frames["bad"].size(), 12u);
  ExpectConsecutive(c.frames["bad"]);
  for (const SmplFrame& f : c.frames["bad"]) {
    for (float v : f.joint_positions) ASSERT_TRUE(std::isfinite(v));
  }
  EXPECT_EQ(c.frames["bad"].back().end_reason.rfind("failed: ", 0), 0u)
      << c.frames["bad"].back().end_reason;
  EXPECT_FALSE(c.frames["good"].back().end_of_stream);
  EXPECT_EQ(service.counters().streams_failed, 1u);
  EXPECT_NE(service.errors().at("generation").find("'bad'"), std::string::npos);
}

// Every accepted stream ends with exactly one end_of_stream frame, also one that produced no
// motion: then a single frame 0, the rest pose at the origin, with its lowest joint on the floor.
void ExpectRestPoseEnd(const std::vector<SmplFrame>& frames, const std::string& what,
                       float fps = 30) {
  ASSERT_EQ(frames.size(), 1u) << what;
  const SmplFrame& f = frames[0];
  EXPECT_EQ(f.frame, 0u) << what;
  EXPECT_EQ(f.segment, 0u) << what;
  EXPECT_TRUE(f.end_of_stream) << what;
  EXPECT_FLOAT_EQ(f.fps, fps) << what;
  EXPECT_FLOAT_EQ(f.root_translation[0], 0.0f) << what;
  EXPECT_FLOAT_EQ(f.root_translation[2], 0.0f) << what;
  EXPECT_GT(f.root_translation[1], 0.5f) << what << ": the pelvis stands above the floor";
  float lowest = f.joint_positions[1];
  for (size_t j = 1; j < f.joint_positions.size(); j += 3)
    lowest = std::min(lowest, f.joint_positions[j]);
  EXPECT_NEAR(lowest, 0.0f, 1e-6f) << what;
  for (size_t j = 0; j < f.local_rotations.size(); j += 4) {
    EXPECT_FLOAT_EQ(f.local_rotations[j], 1.0f) << what << ": the rest pose, joint " << j / 4;
  }
}

// The real model whose end detection ends every latent it samples (an end threshold no latent
// is beyond): every stream's first latent is its end latent, as a trained model's may be.
class EndsAtOnceGenerator final : public DelegatingGenerator {
 public:
  using DelegatingGenerator::DelegatingGenerator;
  StreamOptions DefaultStreamOptions() const override {
    StreamOptions options = inner_.DefaultStreamOptions();
    options.end_threshold = 1e9f;
    return options;
  }
};

TEST(GenerationServiceTest, AStreamWhoseFirstLatentIsTheEndLatentStillEndsWithAFrame) {
  const EndsAtOnceGenerator generator(Model());
  GenerationSettings realtime;
  realtime.on_motion_end = OnMotionEnd::kEnd;
  GenerationSettings idle = BatchSettings();
  idle.on_motion_end = OnMotionEnd::kIdle;  // the idle prompt ends at once too
  idle.idle_prompt = kPrompts[2];
  for (const GenerationSettings& settings : {BatchSettings(), realtime, idle}) {
    const std::string what = std::string(settings.pacing == Pacing::kBatch ? "batch" : "realtime") +
                             (settings.on_motion_end == OnMotionEnd::kIdle ? ", idle" : ", end");
    GenerationService service(generator, Model().text_encoder(), settings);
    Collector c;
    const msgs::CommandReply reply = service.HandleCommand(Start("s", kPrompts[0], 2));
    ASSERT_TRUE(reply.accepted) << reply.reason;
    ASSERT_TRUE(PumpUntil(service, c, [&] { return !service.HasStream("s"); })) << what;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    service.PumpFrames(Clock::now(), c.Sink());
    ExpectRestPoseEnd(c.frames["s"], what);
    EXPECT_EQ(service.counters().frames_published, 1u) << what;
    EXPECT_EQ(service.counters().latents, 0u) << what;
  }
}

TEST(GenerationServiceTest, AStreamWhoseFirstLatentFailsEndsWithAFrame) {
  const PoisonedGenerator generator(Model(), 1);  // NaN in the first latent's first draw
  GenerationService service(generator, Model().text_encoder(), BatchSettings());
  Collector c;
  ASSERT_TRUE(service.HandleCommand(Start("bad", kPrompts[0], 666)).accepted);
  ASSERT_TRUE(PumpUntil(service, c, [&] { return !service.HasStream("bad"); }));
  ExpectRestPoseEnd(c.frames["bad"], "NaN in the first latent");
  EXPECT_EQ(service.counters().streams_failed, 1u);
  EXPECT_NE(service.errors().at("generation").find("'bad'"), std::string::npos);
}

// The real model, its decoded frames pushed out of the codec's range (a value beyond
// kMaxAbsFeature, as a diverging model would give): the codec rejects the first latent's frames.
class OutOfRangeGenerator final : public DelegatingGenerator {
 public:
  using DelegatingGenerator::DelegatingGenerator;
  void NextBatch(const std::vector<MotionStream*>& streams, const std::vector<MotionChunk*>& chunks,
                 std::vector<StreamStatus>* statuses) const override {
    inner_.NextBatch(streams, chunks, statuses);
    for (size_t i = 0; i < chunks.size(); ++i) {
      if ((*statuses)[i] == StreamStatus::kLatent) chunks[i]->frames[0] = 1e7f;
    }
  }
};

TEST(GenerationServiceTest, AStreamWhoseFirstFramesTheCodecRejectsEndsWithAFrame) {
  const OutOfRangeGenerator generator(Model());
  GenerationService service(generator, Model().text_encoder(), BatchSettings());
  Collector c;
  ASSERT_TRUE(service.HandleCommand(Start("far", kPrompts[0], 3)).accepted);
  ASSERT_TRUE(PumpUntil(service, c, [&] { return !service.HasStream("far"); }));
  ExpectRestPoseEnd(c.frames["far"], "the codec rejected the first latent");
  EXPECT_EQ(service.counters().streams_failed, 1u);
  EXPECT_NE(service.errors().at("generation").find("'far'"), std::string::npos);
}

// The real model, except that making a stream of seed 999 waits until the test opens the gate:
// the generation thread is held in that round, so that other streams are certainly not being
// generated.
class GatedGenerator final : public DelegatingGenerator {
 public:
  using DelegatingGenerator::DelegatingGenerator;
  std::unique_ptr<MotionStream> NewStream(const StreamOptions& options,
                                          std::unique_ptr<NoiseSource> noise) const override {
    if (options.seed == 999) {
      std::unique_lock<std::mutex> lock(mutex_);
      held_ = true;
      changed_.notify_all();
      changed_.wait(lock, [&] { return open_; });
    }
    return inner_.NewStream(options, std::move(noise));
  }
  bool WaitUntilHeld() const {
    std::unique_lock<std::mutex> lock(mutex_);
    return changed_.wait_for(lock, std::chrono::seconds(30), [&] { return held_; });
  }
  void Open() const {
    std::lock_guard<std::mutex> lock(mutex_);
    open_ = true;
    changed_.notify_all();
  }

 private:
  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  mutable bool held_ = false, open_ = false;
};

TEST(GenerationServiceTest, AStreamStoppedOrReplacedBeforeItsFirstFrameEndsWithAFrame) {
  for (const Pacing pacing : {Pacing::kBatch, Pacing::kRealTime}) {
    const std::string what = pacing == Pacing::kBatch ? "batch" : "realtime";
    const GatedGenerator generator(Model());
    GenerationSettings settings = BatchSettings();
    settings.pacing = pacing;
    settings.fps = kSlowFps;
    settings.capacity_margin = 1;
    settings.max_batch = 1;  // the held round has only the gate's stream
    GenerationService service(generator, Model().text_encoder(), settings);
    struct OpenAtExit {  // before the service's destructor joins its thread, whatever failed
      const GatedGenerator& gate;
      ~OpenAtExit() { gate.Open(); }
    } open_at_exit{generator};
    Collector c;
    ASSERT_TRUE(service.HandleCommand(Start("gate", kPrompts[0], 999)).accepted);
    ASSERT_TRUE(generator.WaitUntilHeld());
    // The generation thread is held: these streams get no latent before they end.
    ASSERT_TRUE(service.HandleCommand(Start("stopped", kPrompts[0], 1)).accepted);
    ASSERT_TRUE(service.HandleCommand(Command("stopped", CommandAction::kStop)).accepted);
    const msgs::CommandReply first = service.HandleCommand(Start("replaced", kPrompts[0], 2));
    ASSERT_TRUE(first.accepted) << first.reason;
    const msgs::CommandReply again = service.HandleCommand(Start("replaced", kPrompts[1], 3));
    ASSERT_TRUE(again.accepted) << again.reason;
    EXPECT_NE(again.reason.find("replaced"), std::string::npos) << again.reason;
    service.PumpFrames(Clock::now(), c.Sink());
    ExpectRestPoseEnd(c.frames["stopped"], what + ", stopped", kSlowFps);
    EXPECT_FALSE(service.HasStream("stopped"));
    ExpectRestPoseEnd(c.frames["replaced"], what + ", replaced", kSlowFps);
    EXPECT_TRUE(service.HasStream("replaced")) << "the new stream runs";
    generator.Open();
    ASSERT_TRUE(PumpUntil(service, c, [&] { return c.frames["replaced"].size() >= 9; }));
    const auto& replaced = c.frames["replaced"];
    // The new stream's frames follow the old one's end, numbered from 0 again.
    for (size_t i = 1; i < replaced.size(); ++i) {
      EXPECT_EQ(replaced[i].frame, i - 1) << what;
      EXPECT_FLOAT_EQ(replaced[i].fps, kSlowFps) << what;
      EXPECT_FALSE(replaced[i].end_of_stream) << what;
    }
    EXPECT_EQ(c.frames["stopped"].size(), 1u) << what << ": nothing after the end";
  }
}

TEST(GenerationServiceTest, AReplacedStreamEndsWithAFrameBeforeTheNewStreamBegins) {
  GenerationService service(Model(), Model().text_encoder(), BatchSettings());
  std::vector<SmplFrame> order;  // every frame, in publication order
  const auto sink = [&](SmplFrame& f) { order.push_back(f); };
  const auto pump_until = [&](const std::function<bool()>& done) {
    const auto deadline = Clock::now() + std::chrono::seconds(60);
    while (!done() && Clock::now() < deadline) {
      service.PumpFrames(Clock::now(), sink);
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return done();
  };
  ASSERT_TRUE(service.HandleCommand(Start("r", kPrompts[0], 1)).accepted);
  ASSERT_TRUE(pump_until([&] { return order.size() >= 10; }));
  const size_t first_run = order.size();
  const msgs::CommandReply reply = service.HandleCommand(Start("r", kPrompts[1], 2));
  ASSERT_TRUE(reply.accepted) << reply.reason;
  ASSERT_TRUE(pump_until([&] { return order.back().frame >= 8 && order.size() > first_run + 8; }));
  // One run 0..k ending in its end_of_stream frame, then a new run from 0.
  size_t restart = 0;
  for (size_t i = 1; i < order.size(); ++i) {
    if (order[i].frame == 0) {
      ASSERT_EQ(restart, 0u) << "a second restart at " << i;
      restart = i;
    }
  }
  ASSERT_GT(restart, first_run - 1);
  EXPECT_TRUE(order[restart - 1].end_of_stream);
  EXPECT_EQ(order[restart - 1].end_reason, "replaced");
  ExpectConsecutive(std::vector<SmplFrame>(order.begin(), order.begin() + restart));
  ExpectConsecutive(std::vector<SmplFrame>(order.begin() + restart, order.end()), false);
  EXPECT_EQ(service.counters().streams_started, 2u);
}

TEST(GenerationServiceTest, EndAllStreamsGivesEachStreamItsEndOfStreamFrame) {
  for (const Pacing pacing : {Pacing::kBatch, Pacing::kRealTime}) {
    const std::string what = pacing == Pacing::kBatch ? "batch" : "realtime";
    GenerationSettings settings = BatchSettings();
    settings.pacing = pacing;
    settings.fps = kSlowFps;
    settings.capacity_margin = 1;
    settings.on_motion_end = OnMotionEnd::kIdle;
    settings.idle_prompt = kPrompts[2];
    GenerationService service(Model(), Model().text_encoder(), settings);
    Collector c;
    ASSERT_TRUE(service.HandleCommand(Start("a", kPrompts[0], 1)).accepted);
    ASSERT_TRUE(service.HandleCommand(Start("b", kPrompts[1], 2)).accepted);
    ASSERT_TRUE(PumpUntil(service, c,
                          [&] { return c.frames["a"].size() >= 8 && c.frames["b"].size() >= 8; }));
    ASSERT_TRUE(service.HandleCommand(Start("b", kPrompts[0], 3)).accepted);  // b replaced
    service.EndAllStreams(Clock::now(), c.Sink());
    EXPECT_FALSE(service.HasStream("a")) << what;
    EXPECT_FALSE(service.HasStream("b")) << what;
    ExpectConsecutive(c.frames["a"], true, kSlowFps);
    EXPECT_EQ(c.frames["a"].back().end_reason, "shutdown") << what;
    // b: its first run ends, then the new stream ends at once with one frame 0 (the rest pose,
    // or its first frame if its first latent was made in the meantime).
    const auto& b = c.frames["b"];
    ASSERT_GE(b.size(), 2u) << what;
    ExpectConsecutive(std::vector<SmplFrame>(b.begin(), b.end() - 1), true, kSlowFps);
    EXPECT_EQ(b.back().frame, 0u) << what;
    EXPECT_TRUE(b.back().end_of_stream) << what;
    EXPECT_EQ(b.back().end_reason, "shutdown") << what;
    EXPECT_EQ(b[b.size() - 2].end_reason, "replaced") << what;
    const GenerationCounters counters = service.counters();
    EXPECT_EQ(counters.streams_active, 0u) << what;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    const size_t total = c.frames["a"].size() + b.size();
    service.PumpFrames(Clock::now(), c.Sink());
    EXPECT_EQ(c.frames["a"].size() + c.frames["b"].size(), total) << what << ": nothing more";
  }
}

TEST(GenerationServiceTest, StartsBeyondTheRealTimeCapacityAreRefusedSayingSo) {
  {
    // A margin no round fits in: one stream is admitted (not in real time), the next refused.
    GenerationSettings settings;
    settings.capacity_margin = 1e-9;
    GenerationService service(Model(), Model().text_encoder(), settings);
    const Capacity capacity = service.capacity();
    EXPECT_EQ(capacity.streams, 1);
    EXPECT_FALSE(capacity.real_time);
    EXPECT_GT(capacity.period_ms, 0.0);
    EXPECT_NEAR(capacity.budget_ms, 4 / 30.0 * 1000, 1e-9);
    const msgs::CommandReply first = service.HandleCommand(Start("one", kPrompts[0], 1));
    ASSERT_TRUE(first.accepted) << first.reason;
    EXPECT_NE(first.reason.find("capacity 1 stream, not in real time, 1 running (round of 1: "),
              std::string::npos)
        << first.reason;
    const msgs::CommandReply second = service.HandleCommand(Start("two", kPrompts[0], 2));
    EXPECT_FALSE(second.accepted);
    EXPECT_EQ(
        second.reason.find("at capacity: 1 stream, not in real time, 1 running (round of 1: "), 0u)
        << second.reason;
    EXPECT_NE(second.reason.find(" ms of 133 ms); stop one first"), std::string::npos)
        << second.reason;
    // Replacing the running stream is not a new stream: admitted.
    EXPECT_TRUE(service.HandleCommand(Start("one", kPrompts[1], 3)).accepted);
    GenerationCounters counters = service.counters();
    EXPECT_EQ(counters.capacity, 1u);
    EXPECT_EQ(counters.streams_refused_capacity, 1u);
    EXPECT_EQ(counters.commands_rejected, 1u);
    // Once the stream has ended, a start is admitted again.
    ASSERT_TRUE(service.HandleCommand(Command("one", CommandAction::kStop)).accepted);
    Collector c;
    ASSERT_TRUE(PumpUntil(service, c, [&] { return !service.HasStream("one"); }));
    EXPECT_TRUE(service.HandleCommand(Start("two", kPrompts[0], 2)).accepted);
  }
  {
    // The whole budget: the small model serves every stream up to max_streams; each reply says
    // the capacity and the load.
    GenerationSettings settings;
    settings.capacity_margin = 1;
    settings.max_streams = 3;
    GenerationService service(Model(), Model().text_encoder(), settings);
    const Capacity capacity = service.capacity();
    EXPECT_GE(capacity.streams, 1);
    EXPECT_LE(capacity.streams, 3);
    int admitted = 0;
    for (int i = 0; i < 5; ++i) {
      const msgs::CommandReply reply =
          service.HandleCommand(Start("s" + std::to_string(i), kPrompts[0], i + 1));
      if (reply.accepted) {
        ++admitted;
        EXPECT_NE(reply.reason.find(std::to_string(admitted) + " running"), std::string::npos)
            << reply.reason;
      } else {
        EXPECT_EQ(reply.reason.find("at capacity: "), 0u) << reply.reason;
      }
    }
    EXPECT_GE(admitted, 1);
    EXPECT_LE(admitted, 3) << "max_streams stays an upper bound";
    EXPECT_EQ(service.counters().streams_refused_capacity, static_cast<uint64_t>(5 - admitted));
  }
  {
    // Batch pacing: only max_streams limits, whatever the margin.
    GenerationSettings settings = BatchSettings();
    settings.capacity_margin = 1e-9;
    settings.max_streams = 2;
    GenerationService service(Model(), Model().text_encoder(), settings);
    EXPECT_EQ(service.capacity().streams, 2);
    EXPECT_EQ(service.counters().capacity, 2u);
    EXPECT_TRUE(service.HandleCommand(Start("a", kPrompts[0], 1)).accepted);
    EXPECT_TRUE(service.HandleCommand(Start("b", kPrompts[0], 2)).accepted);
    const msgs::CommandReply third = service.HandleCommand(Start("c", kPrompts[0], 3));
    EXPECT_FALSE(third.accepted);
    EXPECT_EQ(third.reason,
              "at capacity: 2 streams, the max_streams of batch pacing, 2 running; "
              "stop one first");
  }
  GenerationSettings bad;
  bad.capacity_margin = 0;
  EXPECT_THROW(GenerationService(Model(), Model().text_encoder(), bad), std::invalid_argument);
  bad.capacity_margin = 1.5;
  EXPECT_THROW(GenerationService(Model(), Model().text_encoder(), bad), std::invalid_argument);
}

TEST(GenerationServiceTest, UnknownWordsAreListedAndAPromptWithoutAKnownWordIsRefused) {
  HashingTextEncoderConfig words = DefaultHashingTextEncoderConfig();
  words.dim = Model().config().transformer.text_dim;
  words.vocabulary = {"walks", "forward", "waves"};
  const HashingTextEncoder encoder(words);
  GenerationService service(Model(), encoder, BatchSettings());

  const msgs::CommandReply some = service.HandleCommand(Start("a", "She walks forward briskly", 1));
  EXPECT_TRUE(some.accepted) << some.reason;
  EXPECT_EQ(some.unknown_words, std::vector<std::string>{"briskly"});
  const msgs::CommandReply appended =
      service.HandleCommand(Command("a", CommandAction::kAppend, "waving like mad, like mad"));
  EXPECT_TRUE(appended.accepted) << appended.reason;
  EXPECT_EQ(appended.unknown_words, (std::vector<std::string>{"like", "mad"}));

  const msgs::CommandReply none = service.HandleCommand(Start("b", "a person dances the salsa", 2));
  EXPECT_FALSE(none.accepted);
  EXPECT_EQ(none.unknown_words, (std::vector<std::string>{"dances", "salsa"}));
  EXPECT_EQ(none.reason,
            "no word the model knows in the prompt (unknown: dances, salsa); kinema_generation "
            "--vocabulary lists the words it knows");
  const msgs::CommandReply nothing = service.HandleCommand(Start("c", "a person", 3));
  EXPECT_FALSE(nothing.accepted);
  EXPECT_TRUE(nothing.unknown_words.empty());
  EXPECT_EQ(nothing.reason.rfind("no word the model knows in the prompt: it names no motion", 0),
            0u)
      << nothing.reason;
  EXPECT_EQ(service.counters().prompts_with_unknown_words, 3u);
  // A stop has no prompt; an embedding has no words.
  EXPECT_TRUE(service.HandleCommand(Command("a", CommandAction::kStop)).unknown_words.empty());

  GenerationSettings accepting = BatchSettings();
  accepting.accept_unknown_prompts = true;
  GenerationService lenient(Model(), encoder, accepting);
  const msgs::CommandReply salsa =
      lenient.HandleCommand(Start("b", "a person dances the salsa", 2));
  EXPECT_TRUE(salsa.accepted) << salsa.reason;
  EXPECT_EQ(salsa.unknown_words, (std::vector<std::string>{"dances", "salsa"}));
}

// With an encoder that reads prompts, the reply says how the prompt was read, and a prompt of
// several parts is accepted as one prompt whose parts the stream plays in turn.
TEST(GenerationServiceTest, AReadPromptIsRepliedWithItsReading) {
  HashingTextEncoderConfig words = DefaultHashingTextEncoderConfig();
  words.dim = Model().config().transformer.text_dim;
  words.vocabulary = {"walks", "forward", "turns", "right", "ninety", "degrees"};
  words.read_prompts = true;
  const HashingTextEncoder encoder(words);
  GenerationService service(Model(), encoder, BatchSettings());
  const msgs::CommandReply reply =
      service.HandleCommand(Start("a", "Stroll ahead, then pivot to the right", 1));
  ASSERT_TRUE(reply.accepted) << reply.reason;
  EXPECT_NE(reply.reason.find("read as: walk forward slowly, then turn right"), std::string::npos)
      << reply.reason;
  EXPECT_TRUE(reply.unknown_words.empty());
  const msgs::CommandReply salsa =
      service.HandleCommand(Start("b", "a person dances the salsa", 2));
  EXPECT_FALSE(salsa.accepted);
  EXPECT_EQ(salsa.unknown_words, (std::vector<std::string>{"dances", "salsa"}));
}

TEST(GenerationServiceTest, SettingsAndIdlePromptAreChecked) {
  GenerationSettings bad = BatchSettings();
  bad.buffer_frames = 0;
  EXPECT_THROW(GenerationService(Model(), Model().text_encoder(), bad), std::invalid_argument);
  bad = BatchSettings();
  bad.max_batch = 0;
  EXPECT_THROW(GenerationService(Model(), Model().text_encoder(), bad), std::invalid_argument);
  bad = BatchSettings();
  bad.publish_lead_frames = -1;
  EXPECT_THROW(GenerationService(Model(), Model().text_encoder(), bad), std::invalid_argument);
  GenerationSettings idle;
  idle.idle_prompt = "not in the table";
  try {
    GenerationService service(Model(), Model().text_encoder(), idle);
    ADD_FAILURE() << "an idle prompt the encoder cannot encode was accepted";
  } catch (const TextEncoderError& e) {
    EXPECT_NE(std::string(e.what()).find("on_motion_end: end"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ParsePacing("fast"), std::invalid_argument);
  EXPECT_EQ(ParseOnMotionEnd("end"), OnMotionEnd::kEnd);
}

}  // namespace
}  // namespace kinema::model
