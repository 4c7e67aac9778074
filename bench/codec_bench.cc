// The 272-dim codec on the per-frame path: streaming decode (what the generation node runs on
// every frame the model emits, in chunks of 4), with and without route B forward kinematics;
// de-normalisation + decode; and the encoder, for reference. Reports frames/s
// (items_per_second, also as the counter frames_per_second) on one thread.
//
//   build/bench/codec_bench --benchmark_format=json --benchmark_repetitions=5
//       --benchmark_report_aggregates_only=true
//
// The input is a synthetic 10 s motion (encoded by EncodeSequence), so the benchmark needs no
// data files; the decoder's cost does not depend on the values.
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "model/motion/motion_codec.h"
#include "model/motion/normalizer.h"
#include "model/motion/rotation.h"

namespace {

using kinema::model::DecoderConfig;
using kinema::model::FeatureMatrix;
using kinema::model::kJointCount;
using kinema::model::SmplPose;

constexpr int kFrames = 300;  // 10 s at 30 fps
constexpr int kChunk = 4;     // frames per latent of the causal TAE

FeatureMatrix SyntheticMotion() {
  const kinema::model::Skeleton skeleton = kinema::model::NeutralSkeleton();
  std::vector<SmplPose> poses(kFrames);
  for (int i = 0; i < kFrames; ++i) {
    const double t = i / 30.0;
    SmplPose& pose = poses[i];
    for (int j = 0; j < kJointCount; ++j) {
      pose.local_rotations[j] = kinema::model::MatrixFromAxisAngle(
          Eigen::Vector3d(0.4 * std::sin(2.0 * t + j), 0.3 * std::sin(1.3 * t - j),
                          0.2 * std::cos(3.0 * t + 0.5 * j)));
    }
    pose.root_position = Eigen::Vector3d(std::sin(0.3 * t), 0.95, 1.2 * t);
    kinema::model::ForwardKinematics(skeleton, pose.root_position, pose.local_rotations,
                                     &pose.positions);
  }
  return kinema::model::EncodeSequence(poses);
}

void Report(benchmark::State& state) {
  const double frames = static_cast<double>(state.iterations()) * kChunk;
  state.SetItemsProcessed(static_cast<int64_t>(frames));
  state.counters["frames_per_second"] = benchmark::Counter(frames, benchmark::Counter::kIsRate);
}

void BM_StreamingDecode(benchmark::State& state) {
  const FeatureMatrix features = SyntheticMotion();
  DecoderConfig config;
  config.forward_kinematics = state.range(0) != 0;
  kinema::model::StreamingDecoder decoder(config);
  std::vector<SmplPose> poses(kChunk);
  Eigen::Index start = 0;
  for (auto _ : state) {
    decoder.DecodeChunk(features.middleRows(start, kChunk), &poses);
    benchmark::DoNotOptimize(poses.data());
    start += kChunk;
    if (start + kChunk > features.rows()) {
      start = 0;
      decoder.Reset();
    }
  }
  Report(state);
}
BENCHMARK(BM_StreamingDecode)->ArgName("fk")->Arg(1)->Arg(0);

void BM_DenormalizeAndDecode(benchmark::State& state) {
  const FeatureMatrix features = SyntheticMotion();
  const kinema::model::FeatureNormalizer normalizer(Eigen::RowVectorXd::Constant(272, 0.1),
                                                    Eigen::RowVectorXd::Constant(272, 1.0));
  FeatureMatrix normalized = features;
  normalizer.Normalize(normalized);
  kinema::model::StreamingDecoder decoder;
  std::vector<SmplPose> poses(kChunk);
  FeatureMatrix chunk(kChunk, 272);
  Eigen::Index start = 0;
  for (auto _ : state) {
    chunk = normalized.middleRows(start, kChunk);
    normalizer.Denormalize(chunk);
    decoder.DecodeChunk(chunk, &poses);
    benchmark::DoNotOptimize(poses.data());
    start += kChunk;
    if (start + kChunk > normalized.rows()) {
      start = 0;
      decoder.Reset();
    }
  }
  Report(state);
}
BENCHMARK(BM_DenormalizeAndDecode);

void BM_EncodeSequence(benchmark::State& state) {
  const std::vector<SmplPose> poses = kinema::model::DecodeSequence(SyntheticMotion());
  for (auto _ : state) {
    FeatureMatrix features = kinema::model::EncodeSequence(poses);
    benchmark::DoNotOptimize(features.data());
  }
  const double frames = static_cast<double>(state.iterations()) * kFrames;
  state.SetItemsProcessed(static_cast<int64_t>(frames));
  state.counters["frames_per_second"] = benchmark::Counter(frames, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_EncodeSequence);

}  // namespace

BENCHMARK_MAIN();
