// Random numbers that line up with numpy: SeedSequence -> PCG64 -> Generator.random(), as
// Gymnasium's reset(seed=...) uses them (numpy/random/bit_generator.pyx, _pcg64.pyx). Other
// draws (integers, normals, shuffles) are batchirl's own, documented below; they are seeded and
// reproducible but not numpy-identical.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace batchirl {

// numpy.random.SeedSequence for a non-negative integer entropy (no spawn key, pool size 4).
class SeedSequence {
 public:
  explicit SeedSequence(uint64_t seed);
  // Arbitrary-size entropy as little-endian 32-bit words (numpy splits big ints this way).
  explicit SeedSequence(std::span<const uint32_t> entropy_words);
  // Decimal string of any length, e.g. "100000000000000000000"; throws Error if not digits.
  static SeedSequence from_decimal(const std::string& decimal);

  // generate_state(n, uint64): n words packed from pairs of uint32, little-endian.
  std::vector<uint64_t> generate_state64(std::size_t n_words) const;

 private:
  void mix_entropy(std::span<const uint32_t> entropy);
  uint32_t pool_[4];
};

// PCG64 (128-bit LCG, XSL-RR output), seeded exactly as numpy's PCG64(SeedSequence).
class Pcg64 {
 public:
  explicit Pcg64(uint64_t seed) : Pcg64(SeedSequence(seed)) {}
  explicit Pcg64(const SeedSequence& seq);

  uint64_t next64();
  // numpy Generator.random(): 53-bit double in [0, 1).
  double uniform() { return static_cast<double>(next64() >> 11) * (1.0 / 9007199254740992.0); }
  // numpy Generator.uniform(low, high): low + (high - low) * u.
  double uniform(double low, double high) { return low + (high - low) * uniform(); }
  // Unbiased integer in [0, n) by Lemire's multiply-shift rejection (not numpy's stream).
  uint64_t below(uint64_t n);
  // Standard normal by the Marsaglia polar method (not numpy's ziggurat).
  double normal();
  // Fisher-Yates shuffle of [first, last) using below().
  template <typename It>
  void shuffle(It first, It last) {
    auto n = static_cast<uint64_t>(last - first);
    for (uint64_t i = n; i > 1; --i) std::swap(first[i - 1], first[below(i)]);
  }

  // The 128-bit state and increment, for checkpoints.
  struct State {
    uint64_t state_hi, state_lo, inc_hi, inc_lo;
    bool has_spare_normal;
    double spare_normal;
  };
  State state() const;
  void set_state(const State& s);

 private:
  unsigned __int128 state_ = 0;
  unsigned __int128 inc_ = 0;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

// An independent stream for one use (`purpose`) of a run's seed: PCG64 seeded by SeedSequence on
// the words (seed low, seed high, purpose), so streams of one seed never overlap in practice.
Pcg64 seeded_stream(uint64_t seed, uint32_t purpose);

}  // namespace batchirl
