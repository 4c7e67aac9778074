// The memory helpers on glibc: what a node frees goes back to the system.
#include "msgs/runtime/free_memory.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <vector>

namespace kinema::msgs {
namespace {

constexpr size_t kMiB = 1 << 20;

size_t ResidentBytes() {
  std::ifstream statm("/proc/self/statm");
  size_t pages = 0, resident = 0;
  statm >> pages >> resident;
  return resident * static_cast<size_t>(sysconf(_SC_PAGESIZE));
}

// A block the compiler cannot optimise away, every page of it touched.
void* Touched(size_t bytes) {
  void* block = std::malloc(bytes);
  EXPECT_NE(block, nullptr);
  std::memset(block, 1, bytes);
  asm volatile("" : : "r"(block) : "memory");
  return block;
}

TEST(FreeMemoryTest, LargeBlocksLeaveWhenFreed) {
  ReturnLargeBlocksWhenFreed();
  const size_t before = ResidentBytes();
  // Without the fixed threshold, freeing the first block raises glibc's mmap threshold to
  // 16 MiB: the smaller ones then come from the heap and stay resident once freed.
  for (size_t mib : {16, 8, 4, 2}) std::free(Touched(mib * kMiB));
  const size_t after = ResidentBytes();
  EXPECT_LT(after, before + 2 * kMiB) << "resident " << before / kMiB << " -> " << after / kMiB
                                      << " MiB after freeing 30 MiB of large blocks";
}

TEST(FreeMemoryTest, FreePagesInTheMiddleOfTheHeapGoBack) {
  // Small blocks come from the heap; a block allocated after them keeps the heap's top in use,
  // so freeing them leaves 48 MiB free, and resident, in its middle.
  std::vector<void*> blocks;
  for (int i = 0; i < 800; ++i) blocks.push_back(Touched(60 * 1024));
  void* pin = Touched(64);
  for (void* block : blocks) std::free(block);
  const size_t freed = ResidentBytes();
  ReturnFreeMemory();
  const size_t trimmed = ResidentBytes();
  EXPECT_GT(freed, trimmed + 20 * kMiB)
      << "resident " << freed / kMiB << " -> " << trimmed / kMiB << " MiB after ReturnFreeMemory";
  std::free(pin);
}

}  // namespace
}  // namespace kinema::msgs
