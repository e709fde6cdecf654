#include "batchirl/core/allocator.h"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace batchirl {

void keep_freed_memory() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 32 << 20);  // glibc's largest: blocks below 32 MiB come from the heap
  mallopt(M_TRIM_THRESHOLD, 1 << 30);   // never shrink the heap below 1 GiB of free top
  mallopt(M_TOP_PAD, 64 << 20);         // grow it 64 MiB at a time
#endif
}

}  // namespace batchirl
