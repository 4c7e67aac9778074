// Retargeting speed: frames per second on one thread, streaming the real clip (644 frames at
// 30 fps, decoded once) through one workspace, for each robot. The stream restarts when the clip
// ends (the first-frame solve, 60 iterations from the initial pose, is in the average once per
// 644 frames). BM_StreamRetarget is what the node runs (StreamRetargeter): kinema_humanoid and
// the G1 with their balance filters (each frame solved twice), kinema_humanoid without. Writes JSON
// with
// --benchmark_format=json; "frames_per_second" is the number.
#include <benchmark/benchmark.h>

#include <string>

#include "model/motion/motion_input.h"
#include "retarget/ik/retarget.h"
#include "retarget/ik/stream_retargeter.h"

namespace {

using kinema::retarget::RetargetModel;

const std::string kSource = KINEMA_SOURCE_DIR;
const std::string kShared = KINEMA_SHARED_DIR;

const std::vector<kinema::msgs::SmplFrame>& Clip() {
  static const std::vector<kinema::msgs::SmplFrame> frames =
      kinema::model::LoadMotion(kShared + "/data/clip_000000_272.npy").frames;
  return frames;
}

RetargetModel Robot(const std::string& name, const std::vector<std::string>& overrides = {}) {
  if (name == "g1") {
    return RetargetModel::Load(kSource + "/assets/robots/unitree_g1/retarget.yaml", overrides);
  }
  if (name == "tpose")
    return RetargetModel::Load(kSource + "/tests/testdata/tpose_bot.retarget.yaml");
  return RetargetModel::Load(kSource + "/assets/robots/kinema_humanoid/retarget.yaml", overrides);
}

void BM_Retarget(benchmark::State& state, const std::string& robot) {
  const RetargetModel model = Robot(robot);
  const std::vector<kinema::msgs::SmplFrame>& clip = Clip();
  kinema::retarget::RetargetData data(model);
  kinema::msgs::RobotFrame out;
  size_t i = 0;
  int64_t iterations = 0;
  for (auto _ : state) {
    if (i == clip.size()) {
      i = 0;
      data.Reset();
    }
    const kinema::retarget::RetargetResult r = Retarget(model, data, clip[i++], &out);
    iterations += r.iterations;
    benchmark::DoNotOptimize(out.joint_positions.data());
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["frames_per_second"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["gauss_newton_iterations"] =
      static_cast<double>(iterations) / static_cast<double>(state.iterations());
  state.counters["dofs"] = model.mj().nv;
  state.counters["targets"] = static_cast<double>(model.targets().size());
}

void BM_StreamRetarget(benchmark::State& state, const std::string& robot, bool balance) {
  const RetargetModel model =
      Robot(robot, {std::string("balance.enabled=") + (balance ? "true" : "false")});
  const std::vector<kinema::msgs::SmplFrame>& clip = Clip();
  kinema::retarget::StreamRetargeter stream(model);
  int64_t ready = 0;
  const kinema::retarget::StreamRetargeter::Sink count =
      [&](const kinema::retarget::RetargetedFrame& f) {
        ++ready;
        benchmark::DoNotOptimize(f.frame.joint_positions.data());
      };
  size_t i = 0;
  for (auto _ : state) {
    if (i == clip.size()) {
      i = 0;
      stream.Flush(count);
      stream.Reset();
    }
    stream.Push(clip[i++], count);
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["frames_per_second"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["frames_ready"] = static_cast<double>(ready);
}

BENCHMARK_CAPTURE(BM_StreamRetarget, kinema_humanoid_balanced, std::string("kinema"), true)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_StreamRetarget, kinema_humanoid_unbalanced, std::string("kinema"), false)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_StreamRetarget, unitree_g1_balanced, std::string("g1"), true)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Retarget, kinema_humanoid, std::string("kinema"))
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Retarget, unitree_g1, std::string("g1"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Retarget, tpose_bot, std::string("tpose"))->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
