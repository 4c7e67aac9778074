// Speed of the sim library with the squat-and-wave motion of the example report (8 s at
// 30 fps), on the shared G1 (../shared/robots/unitree_g1) or on another robot that has the
// G1's hip/knee/ankle pitch, shoulder, elbow and waist joint names:
//   BM_KinematicValidation   kinematic replay checks, frames/s and x real time
//   BM_PhysicsTracking/mode  one physics tracker (free or assisted), x real time
//   BM_BatchValidation/N     everything `kinema_sim validate` runs (kinematic + free + assisted)
//                            on N threads, x real time
//   BM_Render/W/H/MSAA       offscreen EGL rendering of one frame with the physics ghost, fps
// x_real_time counters are motion seconds per wall-clock second.
//
//   build/bench/sim_bench --benchmark_format=json --benchmark_repetitions=5
//       --benchmark_report_aggregates_only=true   (one command line)
//   build/bench/sim_bench --robot=R.xml --scene=SCENE.xml --config=sim.yaml [benchmark flags]
//       (another robot: its MJCF, a scene with a floor, its sim config)
#include <benchmark/benchmark.h>

#include <functional>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>

#include "sim/checks/kinematic_checker.h"
#include "sim/checks/physics_tracker.h"
#include "sim/render/renderer.h"
#include "sim/validation.h"
#include "tests/sim/g1_motions.h"

namespace kinema::sim {
namespace {

// The robot and the motion, converted to qpos once; shared read-only by every benchmark.
struct Fixture {
  explicit Fixture(SimRobot r) : robot(std::move(r)), frames(testing::SquatWaveMotion(robot)) {
    FrameConverter converter(robot);
    qpos.resize(frames.size() * robot.nq());
    for (size_t i = 0; i < frames.size(); ++i) {
      const MotionFrame& f = frames[i];
      converter.ToQpos(f.root_position.data(), f.root_quaternion.data(), f.joints.data(),
                       f.joints.size(), &qpos[i * robot.nq()]);
    }
  }
  FrameSample Sample(size_t i) const {
    FrameSample s;
    s.index = i;
    s.time_s = frames[i].time_s;
    s.qpos = &qpos[i * robot.nq()];
    return s;
  }
  double seconds() const { return frames.back().time_s; }
  SimRobot robot;
  std::vector<MotionFrame> frames;
  std::vector<double> qpos;
};

void SetRates(benchmark::State& state, double frames, double motion_seconds) {
  state.counters["frames_per_s"] =
      benchmark::Counter(frames * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["x_real_time"] =
      benchmark::Counter(motion_seconds * state.iterations(), benchmark::Counter::kIsRate);
}

void BM_KinematicValidation(benchmark::State& state, const Fixture& f) {
  for (auto _ : state) {
    KinematicChecker checker(f.robot, 1, 16);
    for (size_t i = 0; i < f.frames.size(); ++i) checker.Process(f.Sample(i), nullptr);
    benchmark::DoNotOptimize(checker.series().size());
  }
  SetRates(state, f.frames.size(), f.seconds());
}

void BM_PhysicsTracking(benchmark::State& state, const Fixture& f) {
  const TrackingMode mode = state.range(0) == 0 ? TrackingMode::kFree : TrackingMode::kAssisted;
  state.SetLabel(TrackingModeName(mode));
  for (auto _ : state) {
    PhysicsTracker tracker(f.robot, mode, 1, 16);
    for (size_t i = 0; i < f.frames.size(); ++i) tracker.Process(f.Sample(i), nullptr);
    benchmark::DoNotOptimize(tracker.series().size());
  }
  SetRates(state, f.frames.size(), f.seconds());
}

void BM_BatchValidation(benchmark::State& state, const Fixture& f) {
  const int threads = static_cast<int>(state.range(0));
  for (auto _ : state) {
    Validation v(f.robot, "bench", Validation::Mode::kDeferred);
    for (const MotionFrame& m : f.frames) {
      v.AddTimed(m.time_s, m.root_position.data(), m.root_quaternion.data(), m.joints.data(),
                 m.joints.size(), 0.0);
    }
    v.Run(threads);
    benchmark::DoNotOptimize(v.frames());
  }
  SetRates(state, f.frames.size(), f.seconds());
}

void BM_Render(benchmark::State& state, const Fixture& f) {
  const int width = static_cast<int>(state.range(0)), height = static_cast<int>(state.range(1));
  RenderSettings settings = f.robot.settings().render;
  settings.msaa_samples = static_cast<int>(state.range(2));
  Renderer renderer(f.robot.model(), settings, width, height);
  state.SetLabel(std::to_string(width) + "x" + std::to_string(height) + " msaa " +
                 std::to_string(settings.msaa_samples) + ", " + renderer.description());
  size_t i = 0;
  for (auto _ : state) {
    const FrameSample s = f.Sample(i++ % f.frames.size());
    const CameraView view = FollowCamera(settings, s.qpos, f.robot.root_qpos());
    benchmark::DoNotOptimize(renderer.Render(s.qpos, view, width, height, s.qpos).data());
  }
  state.counters["fps"] = benchmark::Counter(state.iterations(), benchmark::Counter::kIsRate);
}

// The robot from --robot/--scene/--config (removed from argv), or the G1.
SimRobot LoadRobot(int* argc, char** argv) {
  std::string mjcf, scene, config;
  int kept = 1;
  for (int i = 1; i < *argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("--robot=", 0) == 0) {
      mjcf = a.substr(8);
    } else if (a.rfind("--scene=", 0) == 0) {
      scene = a.substr(8);
    } else if (a.rfind("--config=", 0) == 0) {
      config = a.substr(9);
    } else {
      argv[kept++] = argv[i];
    }
  }
  *argc = kept;
  if (mjcf.empty() && scene.empty() && config.empty()) return testing::LoadG1();
  if (mjcf.empty() || config.empty()) {
    throw std::invalid_argument(
        "another robot needs --robot=MJCF and --config=YAML (and "
        "--scene=MJCF unless the robot file has a floor)");
  }
  SimSettings settings = LoadSimSettings(msgs::Config::Load(config, {}));
  settings.robot.mjcf = mjcf;
  settings.robot.scene = scene;
  return SimRobot::Load(settings);
}

void RegisterAll(const Fixture& f) {
  benchmark::RegisterBenchmark("BM_KinematicValidation", BM_KinematicValidation, std::cref(f))
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  benchmark::RegisterBenchmark("BM_PhysicsTracking", BM_PhysicsTracking, std::cref(f))
      ->Arg(0)
      ->Arg(1)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  benchmark::RegisterBenchmark("BM_BatchValidation", BM_BatchValidation, std::cref(f))
      ->Arg(1)
      ->Arg(2)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  benchmark::RegisterBenchmark("BM_Render", BM_Render, std::cref(f))
      ->Args({480, 360, 4})
      ->Args({480, 360, 0})
      ->Args({640, 480, 4})
      ->Args({640, 480, 0})
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime()
      ->MinTime(2.0);
}

}  // namespace
}  // namespace kinema::sim

int main(int argc, char** argv) {
  try {
    const kinema::sim::Fixture fixture(kinema::sim::LoadRobot(&argc, argv));
    benchmark::AddCustomContext("robot", fixture.robot.robot().name());
    benchmark::AddCustomContext("robot_hash", fixture.robot.robot().hash());
    kinema::sim::RegisterAll(fixture);
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
  } catch (const std::exception& e) {
    std::cerr << "sim_bench: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
