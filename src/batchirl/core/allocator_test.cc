#include "batchirl/core/allocator.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>

#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)
#include <malloc.h>

namespace batchirl {
namespace {

// After keep_freed_memory a 24 MiB block comes from the heap, not from a fresh mapping (glibc's
// default threshold is 128 KiB, growing only to the largest mapped block freed so far), and
// freeing it keeps the heap: the pages stay with the process for the next step's allocation.
TEST(KeepFreedMemory, LargeBlocksComeFromTheHeapAndStayThere) {
  keep_freed_memory();
  const std::size_t mapped_before = mallinfo2().hblkhd;
  constexpr std::size_t kBytes = 24 << 20;
  auto* block = static_cast<char*>(std::malloc(kBytes));
  ASSERT_NE(block, nullptr);
  std::memset(block, 1, kBytes);
  asm volatile("" : : "g"(block) : "memory");    // the block is used: malloc/free are not elided
  EXPECT_EQ(mallinfo2().hblkhd, mapped_before);  // not mmapped
  const std::size_t heap_in_use = mallinfo2().arena;
  std::free(block);
  EXPECT_EQ(mallinfo2().arena, heap_in_use);  // not trimmed
}

}  // namespace
}  // namespace batchirl
#endif
