#include "batchirl/core/rng.h"

#include <cmath>

#include "batchirl/core/error.h"

namespace batchirl {
namespace {

constexpr uint32_t kInitA = 0x43b0d7e5;
constexpr uint32_t kMultA = 0x931e8875;
constexpr uint32_t kInitB = 0x8b51f9dd;
constexpr uint32_t kMultB = 0x58f38ded;
constexpr uint32_t kMixMultL = 0xca01f9dd;
constexpr uint32_t kMixMultR = 0x4973f715;
constexpr int kXShift = 16;
constexpr std::size_t kPoolSize = 4;

uint32_t hashmix(uint32_t value, uint32_t& hash_const) {
  value ^= hash_const;
  hash_const *= kMultA;
  value *= hash_const;
  value ^= value >> kXShift;
  return value;
}

uint32_t mix(uint32_t x, uint32_t y) {
  uint32_t result = kMixMultL * x - kMixMultR * y;
  result ^= result >> kXShift;
  return result;
}

std::vector<uint32_t> words_of(uint64_t seed) {
  std::vector<uint32_t> words{static_cast<uint32_t>(seed)};
  if (seed >> 32) words.push_back(static_cast<uint32_t>(seed >> 32));
  return words;
}

const unsigned __int128 kPcgMult =
    (static_cast<unsigned __int128>(0x2360ED051FC65DA4ULL) << 64) | 0x4385DF649FCCF645ULL;

}  // namespace

SeedSequence::SeedSequence(uint64_t seed) {
  auto words = words_of(seed);
  mix_entropy(words);
}

SeedSequence::SeedSequence(std::span<const uint32_t> entropy_words) {
  std::vector<uint32_t> words(entropy_words.begin(), entropy_words.end());
  if (words.empty()) words.push_back(0);
  mix_entropy(words);
}

SeedSequence SeedSequence::from_decimal(const std::string& decimal) {
  require(!decimal.empty(), "seed: empty string is not a non-negative integer");
  // Base-2^32 little-endian words, built by repeated multiply-add.
  std::vector<uint32_t> words{0};
  for (char c : decimal) {
    require(c >= '0' && c <= '9', "seed: '{}' is not a non-negative integer", decimal);
    uint64_t carry = static_cast<uint64_t>(c - '0');
    for (auto& w : words) {
      uint64_t v = static_cast<uint64_t>(w) * 10 + carry;
      w = static_cast<uint32_t>(v);
      carry = v >> 32;
    }
    if (carry) words.push_back(static_cast<uint32_t>(carry));
  }
  return SeedSequence(std::span<const uint32_t>(words));
}

void SeedSequence::mix_entropy(std::span<const uint32_t> entropy) {
  uint32_t hash_const = kInitA;
  for (std::size_t i = 0; i < kPoolSize; ++i) {
    pool_[i] = hashmix(i < entropy.size() ? entropy[i] : 0u, hash_const);
  }
  for (std::size_t src = 0; src < kPoolSize; ++src) {
    for (std::size_t dst = 0; dst < kPoolSize; ++dst) {
      if (src != dst) pool_[dst] = mix(pool_[dst], hashmix(pool_[src], hash_const));
    }
  }
  for (std::size_t src = kPoolSize; src < entropy.size(); ++src) {
    for (std::size_t dst = 0; dst < kPoolSize; ++dst) {
      pool_[dst] = mix(pool_[dst], hashmix(entropy[src], hash_const));
    }
  }
}

std::vector<uint64_t> SeedSequence::generate_state64(std::size_t n_words) const {
  uint32_t hash_const = kInitB;
  std::vector<uint32_t> state32(n_words * 2);
  for (std::size_t i = 0; i < state32.size(); ++i) {
    uint32_t v = pool_[i % kPoolSize];
    v ^= hash_const;
    hash_const *= kMultB;
    v *= hash_const;
    v ^= v >> kXShift;
    state32[i] = v;
  }
  std::vector<uint64_t> out(n_words);
  for (std::size_t k = 0; k < n_words; ++k) {
    out[k] =
        static_cast<uint64_t>(state32[2 * k]) | (static_cast<uint64_t>(state32[2 * k + 1]) << 32);
  }
  return out;
}

Pcg64::Pcg64(const SeedSequence& seq) {
  auto v = seq.generate_state64(4);
  unsigned __int128 initstate = (static_cast<unsigned __int128>(v[0]) << 64) | v[1];
  unsigned __int128 initseq = (static_cast<unsigned __int128>(v[2]) << 64) | v[3];
  state_ = 0;
  inc_ = (initseq << 1) | 1;
  state_ = state_ * kPcgMult + inc_;
  state_ += initstate;
  state_ = state_ * kPcgMult + inc_;
}

uint64_t Pcg64::next64() {
  state_ = state_ * kPcgMult + inc_;
  uint64_t hi = static_cast<uint64_t>(state_ >> 64);
  uint64_t lo = static_cast<uint64_t>(state_);
  unsigned rot = static_cast<unsigned>(state_ >> 122);
  uint64_t x = hi ^ lo;
  return (x >> rot) | (x << ((64 - rot) & 63));
}

uint64_t Pcg64::below(uint64_t n) {
  require(n > 0, "Pcg64::below: n must be positive");
  unsigned __int128 m = static_cast<unsigned __int128>(next64()) * n;
  uint64_t low = static_cast<uint64_t>(m);
  if (low < n) {
    uint64_t threshold = -n % n;
    while (low < threshold) {
      m = static_cast<unsigned __int128>(next64()) * n;
      low = static_cast<uint64_t>(m);
    }
  }
  return static_cast<uint64_t>(m >> 64);
}

double Pcg64::normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  double u, v, s;
  do {
    u = 2.0 * uniform() - 1.0;
    v = 2.0 * uniform() - 1.0;
    s = u * u + v * v;
  } while (s >= 1.0 || s == 0.0);
  double f = std::sqrt(-2.0 * std::log(s) / s);
  spare_ = v * f;
  has_spare_ = true;
  return u * f;
}

Pcg64::State Pcg64::state() const {
  return {static_cast<uint64_t>(state_ >> 64),
          static_cast<uint64_t>(state_),
          static_cast<uint64_t>(inc_ >> 64),
          static_cast<uint64_t>(inc_),
          has_spare_,
          spare_};
}

void Pcg64::set_state(const State& s) {
  state_ = (static_cast<unsigned __int128>(s.state_hi) << 64) | s.state_lo;
  inc_ = (static_cast<unsigned __int128>(s.inc_hi) << 64) | s.inc_lo;
  has_spare_ = s.has_spare_normal;
  spare_ = s.spare_normal;
}

Pcg64 seeded_stream(uint64_t seed, uint32_t purpose) {
  const uint32_t words[3] = {static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32),
                             purpose};
  return Pcg64(SeedSequence(std::span<const uint32_t>(words)));
}

}  // namespace batchirl
