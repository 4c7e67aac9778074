#include "msgs/runtime/free_memory.h"

#include <cstdlib>  // first: on glibc it defines __GLIBC__, which the code below depends on

#ifdef __GLIBC__
#include <malloc.h>
#endif

namespace kinema::msgs {

void ReturnLargeBlocksWhenFreed() {
#ifdef __GLIBC__
  // Setting it at all fixes it: glibc stops adjusting a threshold that was set explicitly.
  mallopt(M_MMAP_THRESHOLD, 128 * 1024);
#endif
}

void ReturnFreeMemory() {
#ifdef __GLIBC__
  malloc_trim(0);
#endif
}

}  // namespace kinema::msgs
