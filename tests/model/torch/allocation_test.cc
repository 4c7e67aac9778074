// No heap allocation per DDPM step: a latent sampled with 50 steps allocates exactly as often
// as one sampled with 2 steps. Every tensor ATen creates allocates its TensorImpl with
// operator new, so counting operator new counts tensors too.
#include <atomic>
#include <cstdlib>
#include <memory>
#include <new>

#include "tests/model/parity_fixture.h"

namespace {
std::atomic<int64_t> g_allocations{0};
}  // namespace

// GCC flags free() of what this operator new returned; it is malloc'ed, so free is right.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace kinema::model {
namespace {

// Heap allocations during the second Next() of a stream (the first one warms up).
int64_t AllocationsPerLatent(int sampling_steps) {
  ModelConfig config = parity::ConfigFromManifest();
  config.diffusion.sampling_steps = sampling_steps;
  const std::unique_ptr<MotionStreamer> model =
      MotionStreamer::Load(config, parity::FixtureFiles(), parity::FixtureTextTable());
  StreamOptions options = model->DefaultStreamOptions();
  options.end_threshold = 0;
  std::unique_ptr<MotionStream> stream = model->NewStream(options);
  stream->StartWithFeature(model->empty_text_feature());
  MotionChunk chunk;
  EXPECT_EQ(stream->Next(&chunk), StreamStatus::kLatent);
  const int64_t before = g_allocations.load();
  EXPECT_EQ(stream->Next(&chunk), StreamStatus::kLatent);
  return g_allocations.load() - before;
}

TEST(AllocationTest, NoAllocationPerDenoisingStep) {
  const int64_t with_50 = AllocationsPerLatent(50);
  const int64_t with_2 = AllocationsPerLatent(2);
  std::printf("[allocations] per latent: %lld with 50 steps, %lld with 2 steps\n",
              static_cast<long long>(with_50), static_cast<long long>(with_2));
  EXPECT_EQ(with_50, with_2);
  EXPECT_GT(with_2, 0);  // the counter works (the transformer and the decoder allocate views)
}

}  // namespace
}  // namespace kinema::model
