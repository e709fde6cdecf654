// FNV-1a-style (64-bit) hash over raw bytes: a cheap, stable fingerprint (not cryptographic) for
// telling whether data changed (offline DQN checkpoints, prepared demonstration files).
#pragma once

#include <cstddef>
#include <cstdint>

namespace batchirl {

// FNV-1a's step and prime, from this offset: one digit short of the published basis
// (14695981039346656037), as batchirl's first fingerprint had it. Kept, so that fingerprints
// already written (offline DQN checkpoints, prepared-file records) stay valid; it is no weaker.
inline constexpr uint64_t kFnv1aOffset = 1469598103934665603ULL;

// Continues the hash h over `bytes` bytes at p (start with kFnv1aOffset; chain calls to hash
// several buffers as one).
inline uint64_t fnv1a(const void* p, std::size_t bytes, uint64_t h = kFnv1aOffset) {
  const auto* c = static_cast<const unsigned char*>(p);
  for (std::size_t i = 0; i < bytes; ++i) h = (h ^ c[i]) * 1099511628211ULL;
  return h;
}

}  // namespace batchirl
