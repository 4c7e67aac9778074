// Message encode and decode time per message: SmplFrame (the 30 Hz x streams hot path; target:
// decode <= 10 us per frame) and, for reference, every other type's decoder. Each benchmark
// cycles through 64 different frames of a synthetic walk so values change as in real traffic.
//
//   build/bench/msgs_bench --benchmark_format=json --benchmark_repetitions=5
//       --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "bench/sample_messages.h"
#include "msgs/wire/reader.h"

namespace kinema::bench {
namespace {

constexpr uint64_t kFrames = 64;

std::vector<msgs::SmplFrame> WalkFrames() {
  std::vector<msgs::SmplFrame> frames;
  for (uint64_t i = 0; i < kFrames; ++i) frames.push_back(WalkFrame(i));
  return frames;
}

template <typename Message>
std::vector<std::string> Encoded(const std::vector<Message>& messages) {
  std::vector<std::string> bytes;
  for (const Message& m : messages) bytes.push_back(msgs::Encode(m));
  return bytes;
}

void CountBytes(benchmark::State& state, const std::vector<std::string>& messages) {
  size_t total = 0;
  for (const std::string& m : messages) total += m.size();
  state.counters["bytes"] = static_cast<double>(total) / static_cast<double>(messages.size());
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * total / messages.size()));
}

void BM_EncodeSmplFrame(benchmark::State& state) {
  const std::vector<msgs::SmplFrame> frames = WalkFrames();
  size_t i = 0;
  for (auto _ : state) {
    std::string bytes = msgs::Encode(frames[i++ % kFrames]);
    benchmark::DoNotOptimize(bytes.data());
  }
  CountBytes(state, Encoded(frames));
}
BENCHMARK(BM_EncodeSmplFrame)->Unit(benchmark::kMicrosecond);

// Decodes each of `messages` in turn with `decode`.
template <typename Decoder>
void DecodeLoop(benchmark::State& state, const std::vector<std::string>& messages, Decoder decode) {
  size_t i = 0;
  for (auto _ : state) {
    auto message = decode(messages[i++ % messages.size()]);
    benchmark::DoNotOptimize(&message);
  }
  CountBytes(state, messages);
}

void BM_DecodeSmplFrame(benchmark::State& state) {
  DecodeLoop(state, Encoded(WalkFrames()), msgs::DecodeSmplFrame);
}
BENCHMARK(BM_DecodeSmplFrame)->Unit(benchmark::kMicrosecond);

// What a tool that routes any message pays to read its type tag and version.
void BM_PeekEnvelopeSmplFrame(benchmark::State& state) {
  DecodeLoop(state, Encoded(WalkFrames()), msgs::wire::PeekEnvelope);
}
BENCHMARK(BM_PeekEnvelopeSmplFrame)->Unit(benchmark::kMicrosecond);

void BM_DecodeMotionCommand(benchmark::State& state) {
  DecodeLoop(state, Encoded(std::vector{StartCommand(/*with_embedding=*/false)}),
             msgs::DecodeMotionCommand);
}
BENCHMARK(BM_DecodeMotionCommand)->Unit(benchmark::kMicrosecond);

void BM_DecodeMotionCommandEmbedding768(benchmark::State& state) {
  DecodeLoop(state, Encoded(std::vector{StartCommand(/*with_embedding=*/true)}),
             msgs::DecodeMotionCommand);
}
BENCHMARK(BM_DecodeMotionCommandEmbedding768)->Unit(benchmark::kMicrosecond);

void BM_DecodeCommandReply(benchmark::State& state) {
  DecodeLoop(state, Encoded(std::vector{msgs::CommandReply{true, "started", "bench-walk", {}}}),
             msgs::DecodeCommandReply);
}
BENCHMARK(BM_DecodeCommandReply)->Unit(benchmark::kMicrosecond);

void BM_DecodeRobotDescription(benchmark::State& state) {
  DecodeLoop(state, Encoded(std::vector{G1Description()}), msgs::DecodeRobotDescription);
}
BENCHMARK(BM_DecodeRobotDescription)->Unit(benchmark::kMicrosecond);

void BM_DecodeRobotFrame(benchmark::State& state) {
  std::vector<msgs::RobotFrame> frames;
  for (uint64_t i = 0; i < kFrames; ++i) frames.push_back(G1Frame(i));
  DecodeLoop(state, Encoded(frames), msgs::DecodeRobotFrame);
}
BENCHMARK(BM_DecodeRobotFrame)->Unit(benchmark::kMicrosecond);

void BM_DecodeNodeStatus(benchmark::State& state) {
  DecodeLoop(state, Encoded(std::vector{RetargetStatus()}), msgs::DecodeNodeStatus);
}
BENCHMARK(BM_DecodeNodeStatus)->Unit(benchmark::kMicrosecond);

void BM_DecodeSimReport(benchmark::State& state) {
  DecodeLoop(state, Encoded(std::vector{FinalReport()}), msgs::DecodeSimReport);
}
BENCHMARK(BM_DecodeSimReport)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace kinema::bench

BENCHMARK_MAIN();
