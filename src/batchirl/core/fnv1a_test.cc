#include "batchirl/core/fnv1a.h"

#include <gtest/gtest.h>

#include <string>

namespace batchirl {
namespace {

// Pinned values (fingerprints already on disk depend on them), byte sensitivity, and chaining
// as one buffer.
TEST(Fnv1a, PinnedValuesAndChaining) {
  EXPECT_EQ(fnv1a("", 0), kFnv1aOffset);
  EXPECT_EQ(fnv1a("a", 1), 4953267810257967366ULL);
  EXPECT_NE(fnv1a("a", 1), fnv1a("b", 1));
  EXPECT_EQ(fnv1a("bar", 3, fnv1a("foo", 3)), fnv1a("foobar", 6));
}

}  // namespace
}  // namespace batchirl
